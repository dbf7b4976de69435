name: paper-static-d
drones:
- start:
  - 0.7
  - -1.2
  goal:
  - 9.3
  - 1.2
  start_yaw: 0.0
rovers:
- start:
  - 0.7
  - -1.7
  goal:
  - 9.3
  - 0.7
  start_yaw: 0.0
obstacles:
- kind: tall
  position:
  - 3.4825590389458227
  - 0.8272251776397462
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
  - 2.6090519524893434
  - -0.7261832550991665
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
  - 6.279346413265522
  - -0.6072823914326032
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
  - 4.295509129987924
  - -0.8962427291065612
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
  - 7.887528543900632
  - 1.167191085414193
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
  - 5.197933039688217
  - -0.4301978117029094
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
  - 5.472576687685123
  - -1.3252761291390693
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
  - 3.6929021346824804
  - -2.6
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
  - 3.648344739220602
  - -0.14004679439325313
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
  - 1.8682796809747682
  - -2.3973908018485055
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
  - 1.9594588805837396
  - 0.19397826655012973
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
  - 6.885848967972735
  - 0.08852111897340653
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
  - 4.7086014130835085
  - 1.069388106759029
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
  - 7.738686753918271
  - -0.439929110289903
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
  - 2.799734716113165
  - -1.6777534033332286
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
  - 6.8406916640746624
  - 2.1635538294859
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
  - 7.7477941442075755
  - 2.6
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
  - 5.4649335940294135
  - 1.8838185094511986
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
  - 6.768297126526932
  - 0.938813824067114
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
  - 3.853063390263718
  - 1.9031303165249152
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
