"""Readers and writers: images, camera files, data sets, recordings."""
