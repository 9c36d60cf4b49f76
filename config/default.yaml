# markerservo configuration: the built-in default.
# Every key is described in docs/configuration.md. Lengths in metres,
# angles in degrees where the key says _deg, hues in OpenCV's 0..180.

camera:
  width: 640          # image width [px]
  height: 480         # image height [px]
  hfov_deg: 60        # horizontal field of view; or give fx, fy, cx, cy instead
  distortion: [0, 0, 0, 0, 0]   # k1 k2 p1 p2 k3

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
  name: default
  width: 0.21         # plate size along x (A to B) [m]
  height: 0.148       # plate size along y (A to D) [m]
  plate: "#f5f5f0"    # printed plate colour
  inner_size: 0.02    # side of the inner squares [m]
  outer_size: 0.04    # side of the outer squares [m]
  filter_size: 0      # side of an optional third, shared "filter" square [m]; 0 = none
  markers:            # centres in the board frame [m]: x from A to B, y from A to D
    A: {position: [-0.075, -0.044], inner: red,    outer: black}
    B: {position: [0.075, -0.044],  inner: green,  outer: black}
    C: {position: [0.075, 0.044],   inner: yellow, outer: black}
    D: {position: [-0.075, 0.044],  inner: blue,   outer: black}

detector:
  # The fast detector's colour classifier: board follows the light (white balance, exposure,
  # a lamp) from the tracked board's own colours, bounded by the calibrated ranges; off keeps
  # the calibrated ranges as they are.
  colour_adaptation: off  # off | board
  adaptation_rate: 0.5    # share of the measured correction taken per frame, (0, 1]
  max_gain: 8             # largest correction of a channel's light either way [1, 64]

servo:
  law: pose               # pose | least_squares | triangles (the thesis's) | geometric
  interaction: mean       # current | desired | mean
  depth: measured         # measured (from the marker sizes) | per_marker | constant
  constant_depth: 0.8     # [m], used when depth = constant
  gain_linear: 1.0        # [1/s]: commanded m/s per metre of displacement
  gain_angular: 1.0       # [1/s]: commanded rad/s per radian of rotation
  dead_zone_linear: 0.01  # [m]
  dead_zone_angular: 0.035  # [rad]
  arm_frames: 10          # frames the armed pose is averaged over, outliers rejected
  noise_px: 0.02          # [px]: least centre noise (one sigma); the pose law measures it, takes the larger
  start_sigmas: 3.0       # an axis starts beyond hypot(dead zone, this many of its own sigmas)
  stop_sigmas: 1.0        # and stops start_sigmas - stop_sigmas of its sigmas below that
  sensitivity: [1, 1, 1, 1, 1, 1]  # per-axis factor on the gains: x, y, z, rx, ry, rz
  normalise: false        # the thesis's normalisation: each part at its maximum speed

limits:
  linear_speed: 0.25      # [m/s], ISO 10218-1 reduced speed
  angular_speed: 0.5      # [rad/s]
  linear_accel: 1.0       # [m/s^2]
  angular_accel: 2.0      # [rad/s^2]
  watchdog_ms: 100        # [ms]

axes:
  # robot axis x, y, z, rx, ry, rz <- signed camera axis
  map: [x, y, z, rx, ry, rz]

robot:
  rate_hz: 100            # [Hz]: control loop rate, one command per period to every sink
  # simulated RV-6S home, J1..J6 [deg]: tool pointing down in front of the base, away from
  # the wrist (J5 = 0) and elbow singularities
  home_deg: [0, 0, 45, 0, 45, 0]

sinks:
  # Settings of the robot-side sinks; `markerservo run --sink ...` chooses which run.
  spnav:                  # space-mouse drop-in: libspnav programs with SPNAV_SOCKET=PATH
    socket: auto          # auto: $XDG_RUNTIME_DIR/markerservo-spnav.sock (else ${TMPDIR:-/tmp}/markerservo-UID/spnav.sock, a 0700 directory)
    full_scale: 350       # counts at limits.linear_speed / limits.angular_speed
  udp:                    # UDP twist stream
    host: 127.0.0.1
    port: 47800
    format: json          # json | binary
  dds:                    # ROS 2: geometry_msgs/msg/TwistStamped over DDS (docs/sinks.md)
    topic: /servo_node/delta_twist_cmds   # ROS topic (DDS topic "rt/servo_node/..."): MoveIt Servo's input
    frame_id: base_link   # header.frame_id: the robot's base frame
    domain_id: 0          # ROS_DOMAIN_ID, 0..232
    rate_hz: 0            # [Hz] publications per second, 1..1000; 0 = every command (robot.rate_hz)
  melfa:                  # Mitsubishi MELFA by real-time external control (docs/melfa.md)
    host: 127.0.0.1       # the controller's address (factory default 192.168.0.20)
    port: 10000           # MXT's UDP port
    cycle_ms: 7.11        # [ms]: 7.11 on CR750/CR751 and CR800-Q, 3.5 on CR800-R and CR800-D
    reply_timeout_cycles: 2  # [cycles] a reply is waited for this long
    max_missed: 10        # consecutive missed replies before the sink stops commanding motion
    filter_ms: 10         # [ms] the Mxt filter of the controller program (Mxt 1,0,10)
    command_timeout_ms: 100  # [ms] a twist older than this counts as zero
    max_deviation_mm: 50  # [mm] the target is never stepped further than this from the feedback
    max_deviation_deg: 10 # [deg] the same for the orientation
