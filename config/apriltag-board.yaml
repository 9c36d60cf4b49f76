# The default board's geometry with AprilTags for markers (docs/detection.md, "AprilTag
# boards"): four codes of libapriltag's tag36h11 family, ids 0..3, each 40 mm wide from the
# outside of its black border, on the white plate (the plate around a tag is its quiet zone).
# No colours: the tags are found by their codes.
#   markerservo synth --config config/apriltag-board.yaml --scenario axes -o apriltag.avi
#   markerservo detect --config config/apriltag-board.yaml --input apriltag.avi
board:
  kind: apriltag      # colour (default) | aruco | apriltag
  family: tag36h11    # libapriltag's families: tag36h11 | tagStandard41h12
  name: apriltag-default
  width: 0.21         # plate size along x (A to B) [m]
  height: 0.148       # plate size along y (A to D) [m]
  plate: "#f5f5f0"    # printed plate colour: the tags' white
  outer_size: 0.04    # side of each tag as libapriltag draws it without its white quiet zone [m]:
                      # tag36h11 its black border (8 cells), tagStandard41h12 its data ring (9)
  markers:            # centres in the board frame [m]: x from A to B, y from A to D
    A: {position: [-0.075, -0.044], id: 0}
    B: {position: [0.075, -0.044],  id: 1}
    C: {position: [0.075, 0.044],   id: 2}
    D: {position: [-0.075, 0.044],  id: 3}
