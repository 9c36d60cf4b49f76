# The default board's geometry with ArUco tags for markers (docs/detection.md, "ArUco
# boards"): four codes of OpenCV's 4x4_50 dictionary, ids 0..3, each 40 mm wide with its
# black border, on the white plate. No colours: the tags are found by their codes.
#   markerservo synth --config config/aruco-board.yaml --scenario axes -o aruco.avi
#   markerservo detect --config config/aruco-board.yaml --input aruco.avi
board:
  kind: aruco         # colour (default) | aruco
  dictionary: 4x4_50  # OpenCV's predefined dictionaries: 4x4_50 ... 7x7_1000, aruco_original,
                      # apriltag_16h5 ... apriltag_36h11
  name: aruco-default
  width: 0.21         # plate size along x (A to B) [m]
  height: 0.148       # plate size along y (A to D) [m]
  plate: "#f5f5f0"    # printed plate colour: the tags' white
  outer_size: 0.04    # side of each tag, black border included [m]
  markers:            # centres in the board frame [m]: x from A to B, y from A to D
    A: {position: [-0.075, -0.044], id: 0}
    B: {position: [0.075, -0.044],  id: 1}
    C: {position: [0.075, 0.044],   id: 2}
    D: {position: [-0.075, 0.044],  id: 3}
