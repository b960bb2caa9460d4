# Kitepower V3.25 (25 m2 LEI kite) as flown on 2019-10-08 (dataset README, CC BY 4.0,
# Schelbergen & Schmehl, TU Delft / Kitepower B.V.).
# Mass: canopy 11 + canopy equipment 3.2 + KCU with cover 19.2 + onboard turbine 2.8 = 36.2 kg.
# Area: projected 19.75 m2 used as aerodynamic reference (total 25 m2).
# Tether: Dyneema, 10 mm, 724 kg/m3 -> 0.0569 kg/m.
# The README gives no drum radius or inertia; the log has no winch torque, so kitewind runs this
# system in reel-speed mode, where neither is used. The values below are placeholders of the
# right order for a 100 kW ground station, not data.
# Sensor noise: the log's angles and distance are derived from the kite's GPS, so the tether
# length and angle noise reflect GPS position noise at 200-300 m range, not ground encoders.
name: kitepower-v3
description: "Kitepower V3.25 LEI kite, 2019 TU Delft dataset: 36.2 kg, 19.75 m2 projected, 10 mm tether at 724 kg/m3"
kite_mass: 36.2
kite_area: 19.75
kite_volume: 0.0
tether_diameter: 0.010
tether_density: 724.0
tether_drag_coefficient: 1.1
drum_radius: 0.4
drum_inertia: 40.0
air_density: 1.225
lift_coefficient: 0.8
drag_coefficient: 0.2
roll_gain: 0.3
line_count: 1
process_noise_rate: 100.0
sensor_noise:
  tether_length: 2.0
  tether_angle: 0.01
  tether_force: 200.0
  acceleration: 2.0
  airspeed_squared: 50.0
  gps_position: 3.0
  gps_velocity: 1.0
# Process noise: the default wind and coefficient noise, but more acceleration and velocity
# noise than the simulated EK30: the real LEI kite deforms and its 19 kg control unit swings
# below the wing (Schelbergen & Schmehl 2024), which the point mass does not model. With the
# EK30 defaults (5 m/s^2) the filter trusted the model too much and diverged on this flight;
# 20 m/s^2 and 0.05 m/s were the best of a small grid (docs/validation.md).
process_noise:
  acceleration: 20.0
  velocity: 0.05
