"""deixis: understand human pointing from an RGB-D camera."""
