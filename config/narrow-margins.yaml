# markerservo configuration: the default board with narrow margins. The plate ends 3 mm
# beyond the outer squares (the default board: 10 mm), as on a board cut close to its
# markers; everything not given here is the built-in default (config/default.yaml).
# Print it with `markerservo board --config config/narrow-margins.yaml`.

colours:
  # print: the sRGB colour printed on the board; h, s, v: the HSV ranges classified as it.
  # A hue range with h[0] > h[1] wraps through 0 (red). Inner hues 0, 30, 60 and 115 are far
  # apart, and the black outer squares have no hue at all: a colour cast cannot swap them.
  # Value bounds are multiples of 8 (lower) or one less (upper): they then fall between the
  # cells of the fused classifier's table, which decides those pixels without an HSV test.
  red:    {print: "#d42a2a", h: [170, 10],  s: [125, 255], v: [72, 255]}
  yellow: {print: "#f4d01c", h: [15, 38],   s: [70, 255],  v: [104, 255]}
  green:  {print: "#23a04a", h: [45, 95],   s: [60, 255],  v: [48, 255]}
  blue:   {print: "#2463e6", h: [100, 130], s: [90, 255],  v: [80, 255]}
  black:  {print: "#161616", h: [0, 180],   s: [0, 255],   v: [0, 143]}

board:
  name: narrow-margins
  width: 0.196        # plate size along x: markers' outer squares end 3 mm from its edge [m]
  height: 0.134       # plate size along y [m]
  plate: "#f5f5f0"    # printed plate colour
  inner_size: 0.02    # side of the inner squares [m]
  outer_size: 0.04    # side of the outer squares [m]
  filter_size: 0
  markers:            # centres in the board frame [m]: x from A to B, y from A to D
    A: {position: [-0.075, -0.044], inner: red,    outer: black}
    B: {position: [0.075, -0.044],  inner: green,  outer: black}
    C: {position: [0.075, 0.044],   inner: yellow, outer: black}
    D: {position: [-0.075, 0.044],  inner: blue,   outer: black}
