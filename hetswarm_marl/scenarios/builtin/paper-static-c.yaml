name: paper-static-c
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
  - 3.0862014745774244
  - -1.730013451272522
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
  - 5.408293916109905
  - 2.280660872566708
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
  - 5.87298517802564
  - 0.14640726058582829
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
  - 7.381251747161558
  - -0.4724457887095114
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
  - 4.442489590201571
  - 0.8869794016080271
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
  - 4.831565796132265
  - -1.0441224416609518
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
  - 7.5466378436294
  - 1.1995958076434512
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
  - 2.28110165206547
  - 1.2241993137726308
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
  - 3.913852024687614
  - -0.08905167857054422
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
  - 1.8895632770113016
  - -0.40286741587196184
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
  - 2.5897063978526074
  - -1.0210283303663754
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
  - 2.869706007622381
  - -0.1457453698422363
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
  - 6.7150999238967355
  - -1.368286420817873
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
  - 4.070132137018309
  - -2.479361784794141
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
  - 6.262608390691832
  - 1.1991018205283224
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
  - 1.8180962285405655
  - -1.6199879787569698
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
  - 8.100866235271443
  - 0.2186379894362371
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
  - 3.1239532486101353
  - 2.079166372762694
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
  - 6.618852691118796
  - -2.6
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
  - 8.225852232261213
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
