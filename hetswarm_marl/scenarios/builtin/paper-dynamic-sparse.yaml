name: paper-dynamic-sparse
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
  - 3.5999978202560943
  - 1.1360465324896427
  shape: cylinder
  radius: 0.2
  half_extents:
  - 0.2
  - 0.2
  height: null
  motion:
    kind: linear
    speed: 0.24
    phase_s: 7.012268561527361
    points:
    - - 3.5999978202560943
      - 0.10602520401833182
    - - 3.5999978202560943
      - 2.1660678609609536
    radius: 0.0
- kind: tall
  position:
  - 6.29747436872048
  - -0.3803527272151388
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
  - 2.3384046460862233
  - -0.3356080333276904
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
  - 3.621082783465182
  - -0.47730400254445376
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
  - 4.691933374409263
  - 0.26196862488829153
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
  - 7.5775662782004245
  - -0.24585874835996752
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
  - 5.949855138705775
  - 1.0715250146520645
  shape: cylinder
  radius: 0.25
  half_extents:
  - 0.2
  - 0.2
  height: null
  motion:
    kind: linear
    speed: 0.24
    phase_s: 8.47981568628694
    points:
    - - 5.949855138705775
      - 0.22865198253841412
    - - 5.949855138705775
      - 1.914398046765715
    radius: 0.0
- kind: low
  position:
  - 4.3744431924198155
  - -1.9611249766590104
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
  - 6.306125348194363
  - 2.4828778224096033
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
  - 7.6492457874814805
  - 0.9192822405881155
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
arena:
  x_min: 0.0
  x_max: 10.0
  y_min: -3.0
  y_max: 3.0
  z_max: 3.0
flight_height_m: 1.0
time_limit_s: 60.0
goal_tolerance_m: 0.3
family: dynamic
speed_ratio: 0.6
