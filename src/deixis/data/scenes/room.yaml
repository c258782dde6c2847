# An example scene (the one deixis demo and deixis run synth use): world frame, metres,
# z up (ROS REP 103). Planes: a point on the plane and its normal. Targets: an id and a centre;
# a target on a plane may give its size [width, height] in metres (a panel).
planes:
  - {name: wall, point: [-1.0, 0.0, 0.0], normal: [1.0, 0.0, 0.0]}
  - {name: ceiling, point: [0.0, 0.0, 2.7], normal: [0.0, 0.0, -1.0]}
targets:
  - {id: W1, center: [-1.0, 1.2, 1.5], plane: wall, size: [0.7, 0.7]}
  - {id: W2, center: [-1.0, 0.0, 1.5], plane: wall, size: [0.7, 0.7]}
  - {id: W3, center: [-1.0, -1.2, 1.5], plane: wall, size: [0.7, 0.7]}
  - {id: C1, center: [1.0, 1.0, 2.7], plane: ceiling, size: [0.7, 0.7]}
  - {id: C2, center: [1.0, -1.0, 2.7], plane: ceiling, size: [0.7, 0.7]}
  - {id: cup, center: [1.4, -0.8, 0.0]}
