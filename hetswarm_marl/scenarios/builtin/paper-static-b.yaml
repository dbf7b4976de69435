name: paper-static-b
drones:
- start:
  - 0.7
  - 0.0
  goal:
  - 9.3
  - 0.0
  start_yaw: 0.0
rovers:
- start:
  - 0.7
  - -0.5
  goal:
  - 9.3
  - -0.5
  start_yaw: 0.0
obstacles:
- kind: tall
  position:
  - 5.944035455527264
  - -0.4346849461734271
  shape: cylinder
  radius: 0.2
  half_extents:
  - 0.2
  - 0.2
  height: null
  motion:
    kind: static
    speed: 0.0
    phase_s: 0.0
    points: []
    radius: 0.0
- kind: tall
  position:
  - 2.007903981090416
  - -0.7659366813813416
  shape: cylinder
  radius: 0.2
  half_extents:
  - 0.2
  - 0.2
  height: null
  motion:
    kind: static
    speed: 0.0
    phase_s: 0.0
    points: []
    radius: 0.0
- kind: tall
  position:
  - 3.5751717074484874
  - 0.5549073291632637
  shape: cylinder
  radius: 0.25
  half_extents:
  - 0.2
  - 0.2
  height: null
  motion:
    kind: static
    speed: 0.0
    phase_s: 0.0
    points: []
    radius: 0.0
- kind: tall
  position:
  - 5.477725144819853
  - 0.5851115504218798
  shape: cylinder
  radius: 0.15
  half_extents:
  - 0.2
  - 0.2
  height: null
  motion:
    kind: static
    speed: 0.0
    phase_s: 0.0
    points: []
    radius: 0.0
- kind: tall
  position:
  - 2.5397693919860718
  - 0.052535240680992266
  shape: cylinder
  radius: 0.2
  half_extents:
  - 0.2
  - 0.2
  height: null
  motion:
    kind: static
    speed: 0.0
    phase_s: 0.0
    points: []
    radius: 0.0
- kind: tall
  position:
  - 5.075534680110002
  - -1.0145953036373696
  shape: cylinder
  radius: 0.15
  half_extents:
  - 0.2
  - 0.2
  height: null
  motion:
    kind: static
    speed: 0.0
    phase_s: 0.0
    points: []
    radius: 0.0
- kind: low
  position:
  - 7.4124698291438635
  - 0.7713248055964985
  shape: cylinder
  radius: 0.25
  half_extents:
  - 0.2
  - 0.2
  height: null
  motion:
    kind: static
    speed: 0.0
    phase_s: 0.0
    points: []
    radius: 0.0
- kind: low
  position:
  - 8.152752850038311
  - 2.049427522494406
  shape: cylinder
  radius: 0.15
  half_extents:
  - 0.2
  - 0.2
  height: null
  motion:
    kind: static
    speed: 0.0
    phase_s: 0.0
    points: []
    radius: 0.0
- kind: low
  position:
  - 4.932681973758316
  - -2.2828238498610873
  shape: cylinder
  radius: 0.2
  half_extents:
  - 0.2
  - 0.2
  height: null
  motion:
    kind: static
    speed: 0.0
    phase_s: 0.0
    points: []
    radius: 0.0
- kind: low
  position:
  - 5.702287851219116
  - 2.0646840668097637
  shape: cylinder
  radius: 0.25
  half_extents:
  - 0.2
  - 0.2
  height: null
  motion:
    kind: static
    speed: 0.0
    phase_s: 0.0
    points: []
    radius: 0.0
arena:
  x_min: 0.0
  x_max: 10.0
  y_min: -3.0
  y_max: 3.0
  z_max: 3.0
flight_height_m: 1.0
time_limit_s: 60.0
goal_tolerance_m: 0.3
family: static
speed_ratio: null
