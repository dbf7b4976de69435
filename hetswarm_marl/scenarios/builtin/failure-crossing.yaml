name: failure-crossing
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
  - 5.474179387221733
  - 0.0
  shape: cylinder
  radius: 0.25
  half_extents:
  - 0.2
  - 0.2
  height: null
  motion:
    kind: linear
    speed: 0.8
    phase_s: 0.4146762456290869
    points:
    - - 5.474179387221733
      - -2.0
    - - 5.474179387221733
      - 2.0
    radius: 0.0
- kind: tall
  position:
  - 1.7664140306405964
  - 1.3402152455545335
  shape: cylinder
  radius: 0.15
  half_extents:
  - 0.2
  - 0.2
  height: null
  motion:
    kind: linear
    speed: 0.24
    phase_s: 9.968899160145545
    points:
    - - 1.7664140306405964
      - 0.061973588303305904
    - - 1.7664140306405964
      - 2.618456902805761
    radius: 0.0
- kind: tall
  position:
  - 3.7126199416910337
  - 0.35688700816006075
  shape: cylinder
  radius: 0.25
  half_extents:
  - 0.2
  - 0.2
  height: null
  motion:
    kind: linear
    speed: 0.24
    phase_s: 7.0687148906512665
    points:
    - - 3.7126199416910337
      - -0.5960347444324141
    - - 3.7126199416910337
      - 1.3098087607525355
    radius: 0.0
- kind: tall
  position:
  - 2.3300152746920664
  - -0.20593033025321647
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
  - 7.313803290290301
  - -1.2710508217241274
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
  - 8.134644230210203
  - -0.4590656767054133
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
  - 6.369729498172171
  - -0.6944580741815911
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
  - 7.964570226557706
  - 1.9804950628846045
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
  - 8.206784820371794
  - 0.7401991287406264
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
  - 4.537441365830141
  - -1.1177634143727924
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
  - 3.345210788428025
  - -1.4973544741740719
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
  - 6.159096708084519
  - 0.41512559112112213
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
  - 6.470505673479782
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
  - 6.843126255692004
  - -0.16560235405827292
  shape: cylinder
  radius: 0.15
  half_extents:
  - 0.2
  - 0.2
  height: null
  motion:
    kind: linear
    speed: 0.24
    phase_s: 0.35130978439138094
    points:
    - - 6.843126255692004
      - -1.3707535275357345
    - - 6.843126255692004
      - 1.0395488194191886
    radius: 0.0
- kind: low
  position:
  - 2.783670115852704
  - 1.1719773029907548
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
  - 4.802730247893578
  - 2.190764162799211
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
  - 4.361455536578463
  - 0.005304473599095792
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
  - 2.3757696465832647
  - 2.2783039701077223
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
  - 7.990250030361632
  - -2.566464863642764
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
  - 1.866609553305111
  - -1.35357864819892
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
  - 3.4333298980676332
  - 1.9898199829749341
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
family: failure
speed_ratio: 2.0
