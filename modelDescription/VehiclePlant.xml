<?xml version="1.0" encoding="UTF-8"?>
<!-- Source of the VehiclePlant model description (see README.md: the build adds guid, value
     references, CoSimulation, LogCategories, UnitDefinitions and ModelStructure). -->
<fmiModelDescription fmiVersion="2.0" modelName="VehiclePlant"
  description="14-DOF front-wheel-drive compact car: body (longitudinal, lateral, yaw, roll, pitch, heave), four wheel spins, four unsprung masses; magic-formula tyres with combined slip and relaxation lengths; semi-active dampers; production, development and ride sensors. ISO 8855 axes (x forward, y left, z up)."
  variableNamingConvention="flat" numberOfEventIndicators="0">
  <DefaultExperiment startTime="0.0" stopTime="10.0" stepSize="0.005"/>
  <ModelVariables>
    <ScalarVariable name="steering_wheel_angle" causality="input" variability="continuous"
      description="Steering-wheel angle, left positive">
      <Real unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="drive_torque" causality="input" variability="continuous"
      description="Drive torque at the front axle (total), split equally to the front wheels by the open differential">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="brake_torque_fl" causality="input" variability="continuous"
      description="Brake torque front left (magnitude, &gt;= 0; opposes the wheel spin)">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="brake_torque_fr" causality="input" variability="continuous"
      description="Brake torque front right (magnitude, &gt;= 0; opposes the wheel spin)">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="brake_torque_rl" causality="input" variability="continuous"
      description="Brake torque rear left (magnitude, &gt;= 0; opposes the wheel spin)">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="brake_torque_rr" causality="input" variability="continuous"
      description="Brake torque rear right (magnitude, &gt;= 0; opposes the wheel spin)">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="damper_current_fl" causality="input" variability="continuous"
      description="Damper valve current command front left, clipped to [damper_current_min, damper_current_max] (min = soft)">
      <Real unit="A" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="damper_current_fr" causality="input" variability="continuous"
      description="Damper valve current command front right, clipped to [damper_current_min, damper_current_max] (min = soft)">
      <Real unit="A" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="damper_current_rl" causality="input" variability="continuous"
      description="Damper valve current command rear left, clipped to [damper_current_min, damper_current_max] (min = soft)">
      <Real unit="A" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="damper_current_rr" causality="input" variability="continuous"
      description="Damper valve current command rear right, clipped to [damper_current_min, damper_current_max] (min = soft)">
      <Real unit="A" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="road_height_fl" causality="input" variability="continuous"
      description="Road height under the front left wheel (up positive; ramped linearly over each communication step from the previous value)">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="road_height_fr" causality="input" variability="continuous"
      description="Road height under the front right wheel (up positive; ramped linearly over each communication step from the previous value)">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="road_height_rl" causality="input" variability="continuous"
      description="Road height under the rear left wheel (up positive; ramped linearly over each communication step from the previous value)">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="road_height_rr" causality="input" variability="continuous"
      description="Road height under the rear right wheel (up positive; ramped linearly over each communication step from the previous value)">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="friction_fl" causality="input" variability="continuous"
      description="Road friction factor front left, scales the tyre peak forces (clipped to [0.01, 3])">
      <Real unit="1" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="friction_fr" causality="input" variability="continuous"
      description="Road friction factor front right, scales the tyre peak forces (clipped to [0.01, 3])">
      <Real unit="1" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="friction_rl" causality="input" variability="continuous"
      description="Road friction factor rear left, scales the tyre peak forces (clipped to [0.01, 3])">
      <Real unit="1" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="friction_rr" causality="input" variability="continuous"
      description="Road friction factor rear right, scales the tyre peak forces (clipped to [0.01, 3])">
      <Real unit="1" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="road_bank_angle" causality="input" variability="continuous"
      description="Road bank (cross-slope) angle under the car, positive when the road's left edge is higher: gravity's component -g*sin(angle) acts across the car (a car going straight must steer up the slope), g*cos(angle) into the road, and the lateral accelerometers read g*sin(angle) more">
      <Real unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="vx" causality="output" variability="continuous" initial="calculated"
      description="Longitudinal velocity of the centre of gravity (vehicle yaw frame)">
      <Real unit="m/s" displayUnit="km/h"/>
    </ScalarVariable>
    <ScalarVariable name="vy" causality="output" variability="continuous" initial="calculated"
      description="Lateral velocity of the centre of gravity (vehicle yaw frame, left positive)">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="yaw_rate" causality="output" variability="continuous" initial="calculated"
      description="Yaw rate, left turn positive">
      <Real unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
    <ScalarVariable name="sideslip" causality="output" variability="continuous" initial="calculated"
      description="Vehicle sideslip angle at the centre of gravity, atan2(vy, vx)">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="ax" causality="output" variability="continuous" initial="calculated"
      description="Longitudinal acceleration of the centre of gravity, dvx/dt - yaw_rate*vy (kinematic, no gravity)">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <ScalarVariable name="ay" causality="output" variability="continuous" initial="calculated"
      description="Lateral acceleration of the centre of gravity, dvy/dt + yaw_rate*vx (kinematic, no gravity; on a banked road the accelerometers read g*sin(bank + roll) more)">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <ScalarVariable name="x" causality="output" variability="continuous" initial="calculated"
      description="Global x position of the centre of gravity">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="y" causality="output" variability="continuous" initial="calculated"
      description="Global y position of the centre of gravity">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="yaw" causality="output" variability="continuous" initial="calculated"
      description="Yaw angle (continuous, not wrapped)">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="roll" causality="output" variability="continuous" initial="calculated"
      description="Body roll angle (ISO: positive = left side up, i.e. outward roll in a left turn)">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="pitch" causality="output" variability="continuous" initial="calculated"
      description="Body pitch angle (ISO: positive = nose down)">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="roll_rate" causality="output" variability="continuous" initial="calculated"
      description="Body roll rate">
      <Real unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
    <ScalarVariable name="pitch_rate" causality="output" variability="continuous" initial="calculated"
      description="Body pitch rate">
      <Real unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
    <ScalarVariable name="heave" causality="output" variability="continuous" initial="calculated"
      description="Vertical displacement of the sprung-mass centre of gravity from static equilibrium, up positive">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="heave_velocity" causality="output" variability="continuous" initial="calculated"
      description="Vertical velocity of the sprung-mass centre of gravity, up positive">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="road_wheel_angle" causality="output" variability="continuous" initial="calculated"
      description="Front road-wheel steer angle = steering_wheel_angle / steering_ratio">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="normal_force_fl" causality="output" variability="continuous" initial="calculated"
      description="Tyre normal force front left (&gt;= 0, 0 when the wheel lifts off)">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="normal_force_fr" causality="output" variability="continuous" initial="calculated"
      description="Tyre normal force front right (&gt;= 0, 0 when the wheel lifts off)">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="normal_force_rl" causality="output" variability="continuous" initial="calculated"
      description="Tyre normal force rear left (&gt;= 0, 0 when the wheel lifts off)">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="normal_force_rr" causality="output" variability="continuous" initial="calculated"
      description="Tyre normal force rear right (&gt;= 0, 0 when the wheel lifts off)">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="suspension_velocity_fl" causality="output" variability="continuous" initial="calculated"
      description="Suspension stroke velocity front left, compression positive">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="suspension_velocity_fr" causality="output" variability="continuous" initial="calculated"
      description="Suspension stroke velocity front right, compression positive">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="suspension_velocity_rl" causality="output" variability="continuous" initial="calculated"
      description="Suspension stroke velocity rear left, compression positive">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="suspension_velocity_rr" causality="output" variability="continuous" initial="calculated"
      description="Suspension stroke velocity rear right, compression positive">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="wheel_speed_fl" causality="output" variability="continuous" initial="calculated"
      description="ABS wheel-speed sensor front left: lagged (wheel_speed_sensor_lag plus half a tooth period), noise, bias, quantisation">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="wheel_speed_fr" causality="output" variability="continuous" initial="calculated"
      description="ABS wheel-speed sensor front right: lagged (wheel_speed_sensor_lag plus half a tooth period), noise, bias, quantisation">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="wheel_speed_rl" causality="output" variability="continuous" initial="calculated"
      description="ABS wheel-speed sensor rear left: lagged (wheel_speed_sensor_lag plus half a tooth period), noise, bias, quantisation">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="wheel_speed_rr" causality="output" variability="continuous" initial="calculated"
      description="ABS wheel-speed sensor rear right: lagged (wheel_speed_sensor_lag plus half a tooth period), noise, bias, quantisation">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="steering_wheel_angle_sensor" causality="output" variability="continuous" initial="calculated"
      description="Steering-angle sensor (0.1 deg resolution by default)">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="yaw_rate_sensor" causality="output" variability="continuous" initial="calculated"
      description="Yaw-rate sensor (noise, bias, quantisation, range)">
      <Real unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
    <ScalarVariable name="ay_sensor" causality="output" variability="continuous" initial="calculated"
      description="Lateral accelerometer at the centre of gravity, body fixed, reads the specific force: ay + g*sin(roll + road_bank_angle) minus the roll acceleration lever (standing on a bank whose left edge is higher it reads +g*sin(bank)); noise, bias, quantisation, range">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <ScalarVariable name="ay_front_sensor" causality="output" variability="continuous" initial="calculated"
      description="Lateral accelerometer on the front crosspiece (body fixed, at the front axle plus ay_front_sensor_offset): specific force as ay_sensor, plus the yaw acceleration times its distance ahead of the centre of gravity">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <ScalarVariable name="ay_rear_sensor" causality="output" variability="continuous" initial="calculated"
      description="Lateral accelerometer on the rear crosspiece (body fixed, at the rear axle plus ay_rear_sensor_offset): specific force as ay_sensor, plus the yaw acceleration times its distance ahead of the centre of gravity">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <ScalarVariable name="sideslip_sensor" causality="output" variability="continuous" initial="calculated"
      description="Optical sideslip sensor at the centre of gravity">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="body_accel_fl" causality="output" variability="continuous" initial="calculated"
      description="Vertical accelerometer on the body above the front left wheel; gravity removed (reads the kinematic vertical acceleration, up positive)">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <ScalarVariable name="body_accel_fr" causality="output" variability="continuous" initial="calculated"
      description="Vertical accelerometer on the body above the front right wheel; gravity removed (reads the kinematic vertical acceleration, up positive)">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <ScalarVariable name="body_accel_rl" causality="output" variability="continuous" initial="calculated"
      description="Vertical accelerometer on the body above the rear left wheel; gravity removed (reads the kinematic vertical acceleration, up positive)">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <ScalarVariable name="wheel_accel_fl" causality="output" variability="continuous" initial="calculated"
      description="Vertical accelerometer on the front left unsprung mass; gravity removed, up positive">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <ScalarVariable name="wheel_accel_fr" causality="output" variability="continuous" initial="calculated"
      description="Vertical accelerometer on the front right unsprung mass; gravity removed, up positive">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <ScalarVariable name="stroke_fl" causality="output" variability="continuous" initial="calculated"
      description="Damper stroke sensor front left, compression positive, 0 at static equilibrium">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="stroke_fr" causality="output" variability="continuous" initial="calculated"
      description="Damper stroke sensor front right, compression positive, 0 at static equilibrium">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="stroke_rl" causality="output" variability="continuous" initial="calculated"
      description="Damper stroke sensor rear left, compression positive, 0 at static equilibrium">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="stroke_rr" causality="output" variability="continuous" initial="calculated"
      description="Damper stroke sensor rear right, compression positive, 0 at static equilibrium">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="suspension_stroke_fl" causality="output" variability="continuous" initial="calculated"
      description="Suspension stroke front left (truth), compression positive, 0 at static equilibrium">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="suspension_stroke_fr" causality="output" variability="continuous" initial="calculated"
      description="Suspension stroke front right (truth), compression positive, 0 at static equilibrium">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="suspension_stroke_rl" causality="output" variability="continuous" initial="calculated"
      description="Suspension stroke rear left (truth), compression positive, 0 at static equilibrium">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="suspension_stroke_rr" causality="output" variability="continuous" initial="calculated"
      description="Suspension stroke rear right (truth), compression positive, 0 at static equilibrium">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="wheel_angular_velocity_fl" causality="output" variability="continuous" initial="calculated"
      description="Wheel spin front left (truth)">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="wheel_angular_velocity_fr" causality="output" variability="continuous" initial="calculated"
      description="Wheel spin front right (truth)">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="wheel_angular_velocity_rl" causality="output" variability="continuous" initial="calculated"
      description="Wheel spin rear left (truth)">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="wheel_angular_velocity_rr" causality="output" variability="continuous" initial="calculated"
      description="Wheel spin rear right (truth)">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="slip_ratio_fl" causality="output" variability="continuous" initial="calculated"
      description="Longitudinal slip front left (transient, after the relaxation length), positive when driving">
      <Real unit="1"/>
    </ScalarVariable>
    <ScalarVariable name="slip_ratio_fr" causality="output" variability="continuous" initial="calculated"
      description="Longitudinal slip front right (transient, after the relaxation length), positive when driving">
      <Real unit="1"/>
    </ScalarVariable>
    <ScalarVariable name="slip_ratio_rl" causality="output" variability="continuous" initial="calculated"
      description="Longitudinal slip rear left (transient, after the relaxation length), positive when driving">
      <Real unit="1"/>
    </ScalarVariable>
    <ScalarVariable name="slip_ratio_rr" causality="output" variability="continuous" initial="calculated"
      description="Longitudinal slip rear right (transient, after the relaxation length), positive when driving">
      <Real unit="1"/>
    </ScalarVariable>
    <ScalarVariable name="slip_angle_fl" causality="output" variability="continuous" initial="calculated"
      description="Tyre slip angle front left (transient), positive when it gives a positive (left) lateral force">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="slip_angle_fr" causality="output" variability="continuous" initial="calculated"
      description="Tyre slip angle front right (transient), positive when it gives a positive (left) lateral force">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="slip_angle_rl" causality="output" variability="continuous" initial="calculated"
      description="Tyre slip angle rear left (transient), positive when it gives a positive (left) lateral force">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="slip_angle_rr" causality="output" variability="continuous" initial="calculated"
      description="Tyre slip angle rear right (transient), positive when it gives a positive (left) lateral force">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="longitudinal_force_fl" causality="output" variability="continuous" initial="calculated"
      description="Tyre longitudinal force front left in the wheel frame">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="longitudinal_force_fr" causality="output" variability="continuous" initial="calculated"
      description="Tyre longitudinal force front right in the wheel frame">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="longitudinal_force_rl" causality="output" variability="continuous" initial="calculated"
      description="Tyre longitudinal force rear left in the wheel frame">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="longitudinal_force_rr" causality="output" variability="continuous" initial="calculated"
      description="Tyre longitudinal force rear right in the wheel frame">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="lateral_force_fl" causality="output" variability="continuous" initial="calculated"
      description="Tyre lateral force front left in the wheel frame">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="lateral_force_fr" causality="output" variability="continuous" initial="calculated"
      description="Tyre lateral force front right in the wheel frame">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="lateral_force_rl" causality="output" variability="continuous" initial="calculated"
      description="Tyre lateral force rear left in the wheel frame">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="lateral_force_rr" causality="output" variability="continuous" initial="calculated"
      description="Tyre lateral force rear right in the wheel frame">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="damper_force_fl" causality="output" variability="continuous" initial="calculated"
      description="Damper force front left, compression positive (sign of the stroke velocity)">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="damper_force_fr" causality="output" variability="continuous" initial="calculated"
      description="Damper force front right, compression positive (sign of the stroke velocity)">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="damper_force_rl" causality="output" variability="continuous" initial="calculated"
      description="Damper force rear left, compression positive (sign of the stroke velocity)">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="damper_force_rr" causality="output" variability="continuous" initial="calculated"
      description="Damper force rear right, compression positive (sign of the stroke velocity)">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="damper_current_actual_fl" causality="output" variability="continuous" initial="calculated"
      description="Damper valve current front left after the first-order lag">
      <Real unit="A"/>
    </ScalarVariable>
    <ScalarVariable name="damper_current_actual_fr" causality="output" variability="continuous" initial="calculated"
      description="Damper valve current front right after the first-order lag">
      <Real unit="A"/>
    </ScalarVariable>
    <ScalarVariable name="damper_current_actual_rl" causality="output" variability="continuous" initial="calculated"
      description="Damper valve current rear left after the first-order lag">
      <Real unit="A"/>
    </ScalarVariable>
    <ScalarVariable name="damper_current_actual_rr" causality="output" variability="continuous" initial="calculated"
      description="Damper valve current rear right after the first-order lag">
      <Real unit="A"/>
    </ScalarVariable>
    <ScalarVariable name="effective_rolling_radius_fl" causality="output" variability="continuous" initial="calculated"
      description="Effective rolling radius front left at the tyre's present deflection (wheel ground speed = wheel_angular_velocity * this radius when the tyre does not slip)">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="effective_rolling_radius_fr" causality="output" variability="continuous" initial="calculated"
      description="Effective rolling radius front right at the tyre's present deflection (wheel ground speed = wheel_angular_velocity * this radius when the tyre does not slip)">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="effective_rolling_radius_rl" causality="output" variability="continuous" initial="calculated"
      description="Effective rolling radius rear left at the tyre's present deflection (wheel ground speed = wheel_angular_velocity * this radius when the tyre does not slip)">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="effective_rolling_radius_rr" causality="output" variability="continuous" initial="calculated"
      description="Effective rolling radius rear right at the tyre's present deflection (wheel ground speed = wheel_angular_velocity * this radius when the tyre does not slip)">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="mass" causality="parameter" variability="fixed"
      description="Total vehicle mass (sprung + unsprung)">
      <Real min="0" minExclusive="true" unit="kg" start="1350.0"/>
    </ScalarVariable>
    <ScalarVariable name="wheelbase" causality="parameter" variability="fixed"
      description="Wheelbase">
      <Real min="0" minExclusive="true" unit="m" start="2.6"/>
    </ScalarVariable>
    <ScalarVariable name="cog_to_front_axle" causality="parameter" variability="fixed"
      description="Horizontal distance from the centre of gravity (whole vehicle) to the front axle">
      <Real min="0" minExclusive="true" unit="m" start="1.04"/>
    </ScalarVariable>
    <ScalarVariable name="cog_height" causality="parameter" variability="fixed"
      description="Height of the centre of gravity (whole vehicle) above the ground at static equilibrium">
      <Real min="0" minExclusive="true" unit="m" start="0.55"/>
    </ScalarVariable>
    <ScalarVariable name="track_front" causality="parameter" variability="fixed"
      description="Front track width">
      <Real min="0" minExclusive="true" unit="m" start="1.5"/>
    </ScalarVariable>
    <ScalarVariable name="track_rear" causality="parameter" variability="fixed"
      description="Rear track width">
      <Real min="0" minExclusive="true" unit="m" start="1.48"/>
    </ScalarVariable>
    <ScalarVariable name="yaw_inertia" causality="parameter" variability="fixed"
      description="Yaw moment of inertia of the whole vehicle about its centre of gravity">
      <Real min="0" minExclusive="true" unit="kg.m2" start="2100.0"/>
    </ScalarVariable>
    <ScalarVariable name="roll_inertia" causality="parameter" variability="fixed"
      description="Roll moment of inertia of the sprung mass about its centre of gravity">
      <Real min="0" minExclusive="true" unit="kg.m2" start="380.0"/>
    </ScalarVariable>
    <ScalarVariable name="pitch_inertia" causality="parameter" variability="fixed"
      description="Pitch moment of inertia of the sprung mass about its centre of gravity">
      <Real min="0" minExclusive="true" unit="kg.m2" start="1750.0"/>
    </ScalarVariable>
    <ScalarVariable name="unsprung_mass_front" causality="parameter" variability="fixed"
      description="Unsprung mass per front corner (centre at the wheel centre)">
      <Real min="0" minExclusive="true" unit="kg" start="35.0"/>
    </ScalarVariable>
    <ScalarVariable name="unsprung_mass_rear" causality="parameter" variability="fixed"
      description="Unsprung mass per rear corner (centre at the wheel centre)">
      <Real min="0" minExclusive="true" unit="kg" start="30.0"/>
    </ScalarVariable>
    <ScalarVariable name="roll_centre_height_front" causality="parameter" variability="fixed"
      description="Front roll-centre height above the ground">
      <Real unit="m" start="0.05"/>
    </ScalarVariable>
    <ScalarVariable name="roll_centre_height_rear" causality="parameter" variability="fixed"
      description="Rear roll-centre height above the ground">
      <Real unit="m" start="0.12"/>
    </ScalarVariable>
    <ScalarVariable name="pitch_centre_height" causality="parameter" variability="fixed"
      description="Height of the pitch centre (anti-dive / anti-squat geometry), on the vertical through the sprung centre of gravity">
      <Real unit="m" start="0.08"/>
    </ScalarVariable>
    <ScalarVariable name="steering_ratio" causality="parameter" variability="fixed"
      description="Steering ratio, steering-wheel angle / road-wheel angle">
      <Real min="0" minExclusive="true" unit="1" start="15.0"/>
    </ScalarVariable>
    <ScalarVariable name="spring_stiffness_front" causality="parameter" variability="fixed"
      description="Front suspension spring rate at the wheel">
      <Real min="0" minExclusive="true" unit="N/m" start="26000.0"/>
    </ScalarVariable>
    <ScalarVariable name="spring_stiffness_rear" causality="parameter" variability="fixed"
      description="Rear suspension spring rate at the wheel">
      <Real min="0" minExclusive="true" unit="N/m" start="22000.0"/>
    </ScalarVariable>
    <ScalarVariable name="anti_roll_stiffness_front" causality="parameter" variability="fixed"
      description="Front anti-roll bar roll stiffness">
      <Real min="0" unit="N.m/rad" start="20000.0"/>
    </ScalarVariable>
    <ScalarVariable name="anti_roll_stiffness_rear" causality="parameter" variability="fixed"
      description="Rear anti-roll bar roll stiffness">
      <Real min="0" unit="N.m/rad" start="27000.0"/>
    </ScalarVariable>
    <ScalarVariable name="suspension_travel_compression" causality="parameter" variability="fixed"
      description="Compression travel from static to the bump stop">
      <Real min="0" minExclusive="true" unit="m" start="0.07"/>
    </ScalarVariable>
    <ScalarVariable name="suspension_travel_rebound" causality="parameter" variability="fixed"
      description="Rebound travel from static to the rebound stop">
      <Real min="0" minExclusive="true" unit="m" start="0.09"/>
    </ScalarVariable>
    <ScalarVariable name="bump_stop_stiffness" causality="parameter" variability="fixed"
      description="Stiffness of the bump and rebound stops (added beyond the travel)">
      <Real min="0" unit="N/m" start="200000.0"/>
    </ScalarVariable>
    <ScalarVariable name="tyre_vertical_stiffness" causality="parameter" variability="fixed"
      description="Tyre vertical stiffness">
      <Real min="0" minExclusive="true" unit="N/m" start="200000.0"/>
    </ScalarVariable>
    <ScalarVariable name="tyre_vertical_damping" causality="parameter" variability="fixed"
      description="Tyre vertical damping">
      <Real min="0" unit="N.s/m" start="100.0"/>
    </ScalarVariable>
    <ScalarVariable name="rolling_radius_fl" causality="parameter" variability="fixed"
      description="Effective rolling radius front left at the corner's static load on a level road (the effective radius then varies with the tyre's deflection, see tyre_effective_radius_b)">
      <Real min="0" minExclusive="true" unit="m" start="0.3"/>
    </ScalarVariable>
    <ScalarVariable name="rolling_radius_fr" causality="parameter" variability="fixed"
      description="Effective rolling radius front right at the corner's static load on a level road (the effective radius then varies with the tyre's deflection, see tyre_effective_radius_b)">
      <Real min="0" minExclusive="true" unit="m" start="0.3"/>
    </ScalarVariable>
    <ScalarVariable name="rolling_radius_rl" causality="parameter" variability="fixed"
      description="Effective rolling radius rear left at the corner's static load on a level road (the effective radius then varies with the tyre's deflection, see tyre_effective_radius_b)">
      <Real min="0" minExclusive="true" unit="m" start="0.3"/>
    </ScalarVariable>
    <ScalarVariable name="rolling_radius_rr" causality="parameter" variability="fixed"
      description="Effective rolling radius rear right at the corner's static load on a level road (the effective radius then varies with the tyre's deflection, see tyre_effective_radius_b)">
      <Real min="0" minExclusive="true" unit="m" start="0.3"/>
    </ScalarVariable>
    <ScalarVariable name="tyre_effective_radius_b" causality="parameter" variability="fixed"
      description="Effective rolling radius law (Pacejka MF 6.1, BREFF): R_e = R_0 - (Fz0/Cz) (D atan(B rho) + F rho), rho the tyre deflection over its value Fz0/Cz at tyre_nominal_load (Cz = tyre_vertical_stiffness); R_0 per wheel from rolling_radius_* at the static load. D = F = 0: constant radius">
      <Real min="0" unit="1" start="8.4"/>
    </ScalarVariable>
    <ScalarVariable name="tyre_effective_radius_d" causality="parameter" variability="fixed"
      description="Effective rolling radius law, DREFF: the atan part of the fall of the radius with the deflection (radial tyre, belt nearly inextensible)">
      <Real min="0" unit="1" start="0.26"/>
    </ScalarVariable>
    <ScalarVariable name="tyre_effective_radius_f" causality="parameter" variability="fixed"
      description="Effective rolling radius law, FREFF: the linear part (fraction of the deflection by which the radius falls at high load)">
      <Real min="0" unit="1" start="0.07"/>
    </ScalarVariable>
    <ScalarVariable name="wheel_inertia_front" causality="parameter" variability="fixed"
      description="Spin inertia of a front wheel (with its share of the drivetrain)">
      <Real min="0" minExclusive="true" unit="kg.m2" start="1.2"/>
    </ScalarVariable>
    <ScalarVariable name="wheel_inertia_rear" causality="parameter" variability="fixed"
      description="Spin inertia of a rear wheel">
      <Real min="0" minExclusive="true" unit="kg.m2" start="0.9"/>
    </ScalarVariable>
    <ScalarVariable name="tyre_nominal_load" causality="parameter" variability="fixed"
      description="Nominal tyre load Fz0 at which the tyre data below are given">
      <Real min="0" minExclusive="true" unit="N" start="4000.0"/>
    </ScalarVariable>
    <ScalarVariable name="tyre_friction_front" causality="parameter" variability="fixed"
      description="Front tyre lateral peak friction at the nominal load">
      <Real min="0" minExclusive="true" unit="1" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="tyre_friction_rear" causality="parameter" variability="fixed"
      description="Rear tyre lateral peak friction at the nominal load">
      <Real min="0" minExclusive="true" unit="1" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="tyre_friction_longitudinal_ratio" causality="parameter" variability="fixed"
      description="Longitudinal / lateral peak friction ratio">
      <Real min="0" minExclusive="true" unit="1" start="1.2"/>
    </ScalarVariable>
    <ScalarVariable name="tyre_friction_load_sensitivity" causality="parameter" variability="fixed"
      description="Friction drop per unit of normalised load increase: mu = mu0 (1 - k (Fz/Fz0 - 1))">
      <Real min="0" max="1" maxExclusive="true" unit="1" start="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="tyre_cornering_stiffness_front" causality="parameter" variability="fixed"
      description="Front tyre cornering stiffness at the nominal load">
      <Real min="0" minExclusive="true" unit="N/rad" start="46000.0"/>
    </ScalarVariable>
    <ScalarVariable name="tyre_cornering_stiffness_rear" causality="parameter" variability="fixed"
      description="Rear tyre cornering stiffness at the nominal load (rear tyres at a higher inflation pressure)">
      <Real min="0" minExclusive="true" unit="N/rad" start="55000.0"/>
    </ScalarVariable>
    <ScalarVariable name="tyre_cornering_stiffness_load_sensitivity" causality="parameter" variability="fixed"
      description="Degressive load dependence: C(Fz) = C0 f (1 + k (1 - f)), f = Fz/Fz0 (held at its peak beyond)">
      <Real min="0" max="1" maxExclusive="true" unit="1" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="tyre_slip_stiffness" causality="parameter" variability="fixed"
      description="Longitudinal slip stiffness at the nominal load (proportional to the load)">
      <Real min="0" minExclusive="true" unit="N" start="86000.0"/>
    </ScalarVariable>
    <ScalarVariable name="tyre_shape_lateral" causality="parameter" variability="fixed"
      description="Magic-formula shape factor C, lateral">
      <Real min="0" max="2" minExclusive="true" maxExclusive="true" unit="1" start="1.3"/>
    </ScalarVariable>
    <ScalarVariable name="tyre_curvature_lateral" causality="parameter" variability="fixed"
      description="Magic-formula curvature factor E, lateral (&lt; 1)">
      <Real max="1" maxExclusive="true" unit="1" start="-0.5"/>
    </ScalarVariable>
    <ScalarVariable name="tyre_shape_longitudinal" causality="parameter" variability="fixed"
      description="Magic-formula shape factor C, longitudinal">
      <Real min="0" max="2" minExclusive="true" maxExclusive="true" unit="1" start="1.65"/>
    </ScalarVariable>
    <ScalarVariable name="tyre_curvature_longitudinal" causality="parameter" variability="fixed"
      description="Magic-formula curvature factor E, longitudinal (&lt; 1)">
      <Real max="1" maxExclusive="true" unit="1" start="0.34"/>
    </ScalarVariable>
    <ScalarVariable name="relaxation_length_lateral" causality="parameter" variability="fixed"
      description="Tyre lateral relaxation length">
      <Real min="0" minExclusive="true" unit="m" start="0.4"/>
    </ScalarVariable>
    <ScalarVariable name="relaxation_length_longitudinal" causality="parameter" variability="fixed"
      description="Tyre longitudinal relaxation length">
      <Real min="0" minExclusive="true" unit="m" start="0.15"/>
    </ScalarVariable>
    <ScalarVariable name="tyre_low_speed" causality="parameter" variability="fixed"
      description="Below this speed of the wheel over the road the tyre's transient slip gets the low-speed damping (Pacejka 2006, 7.2: at vanishing speed the relaxation-length model is an undamped spring): the slip the force is computed from is u / sigma + w tau (du/dt) / sigma, w = (1 + cos(pi |Vx| / tyre_low_speed)) / 2; and a contact patch come to rest on the road (slip velocity below 0.05 m/s) has a slip beyond its force peak scaled back to the slip of the rising branch with the same force, so that a locked tyre's slip is not a stored deflection that springs the stopped car back; 0: none">
      <Real min="0" unit="m/s" start="2.0"/>
    </ScalarVariable>
    <ScalarVariable name="tyre_low_speed_damping_lateral" causality="parameter" variability="fixed"
      description="Low-speed damping time tau of the lateral slip (the car on its lateral tyre springs at standstill, about 3 Hz, damped about 0.7 of critical)">
      <Real min="0" unit="s" start="0.07"/>
    </ScalarVariable>
    <ScalarVariable name="tyre_low_speed_damping_longitudinal" causality="parameter" variability="fixed"
      description="Low-speed damping time tau of the longitudinal slip (the wheel's spin on its longitudinal tyre spring at standstill, about 35 Hz, damped about 0.7 of critical)">
      <Real min="0" unit="s" start="0.006"/>
    </ScalarVariable>
    <ScalarVariable name="rolling_resistance" causality="parameter" variability="fixed"
      description="Rolling-resistance coefficient (torque f*Fz*R on each wheel)">
      <Real min="0" unit="1" start="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="drag_area" causality="parameter" variability="fixed"
      description="Aerodynamic drag coefficient times frontal area, in m2 (drag acts at the sprung centre of gravity)">
      <Real min="0" unit="m2" start="0.65"/>
    </ScalarVariable>
    <ScalarVariable name="air_density" causality="parameter" variability="fixed"
      description="Air density, in kg/m3">
      <Real min="0" unit="kg/m3" start="1.2"/>
    </ScalarVariable>
    <ScalarVariable name="brake_speed_threshold" causality="parameter" variability="fixed"
      description="Wheel speed below which the rolling-resistance torque, and with brake_hold_speed 0 the brake torque too, fade linearly to zero (a smooth stop); widened to 0.8 T internal_step / wheel inertia, T the brake plus rolling-resistance torque, to stay inside the RK4 stability region">
      <Real min="0" minExclusive="true" unit="rad/s" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="brake_hold_speed" causality="parameter" variability="fixed"
      description="Stick-slip friction of the brakes (Karnopp; the brake torque is Coulomb friction, its full value against the spin): a braked wheel whose spin changes sign, or is slower than this, sticks while the brake torque can hold it against the drive torque and the tyre's force at rest (its spin held at 0), and slips again when it cannot or the brake is released; a wheel that slipped sticks again, while still slower than this, only once its brake holds it with a 10 % margin (without it if its spin changes sign); 0: off, the brake torque fades below brake_speed_threshold (a viscous brake)">
      <Real min="0" unit="rad/s" start="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="damper_time_constant" causality="parameter" variability="fixed"
      description="First-order lag of the damper valve current">
      <Real min="0" unit="s" start="0.015"/>
    </ScalarVariable>
    <!-- the damper map, shared with the SkyhookController (damper_map.xml) -->
    <ParameterGroup ref="damper_map"/>
    <ScalarVariable name="damper_force_scale" causality="parameter" variability="fixed"
      description="Factor on every damper force (1 = the map; a test knob, e.g. to measure natural frequencies)">
      <Real min="0" unit="1" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="vx_start" causality="parameter" variability="fixed"
      description="Initial speed (straight ahead, wheels spinning at vx/R, static equilibrium)">
      <Real unit="m/s" displayUnit="km/h" start="22.22222222222222"/>
    </ScalarVariable>
    <ScalarVariable name="internal_step" causality="parameter" variability="fixed"
      description="Fixed internal RK4 step (independent of the communication step)">
      <Real min="0" minExclusive="true" unit="s" start="0.001"/>
    </ScalarVariable>
    <ScalarVariable name="seed" causality="parameter" variability="fixed"
      description="Seed of the sensor-noise generator (same seed, same noise)">
      <Integer start="1"/>
    </ScalarVariable>
    <ScalarVariable name="ideal_sensors" causality="parameter" variability="fixed"
      description="If true every sensor output equals the truth (no noise, bias, quantisation, lag or range)">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="yaw_rate_sensor_noise" causality="parameter" variability="fixed"
      description="Yaw-rate sensor: noise standard deviation">
      <Real min="0" unit="rad/s" displayUnit="deg/s" start="0.003490658503988659"/>
    </ScalarVariable>
    <ScalarVariable name="yaw_rate_sensor_bias" causality="parameter" variability="fixed"
      description="Yaw-rate sensor: bias">
      <Real unit="rad/s" displayUnit="deg/s" start="0.003490658503988659"/>
    </ScalarVariable>
    <ScalarVariable name="yaw_rate_sensor_quantum" causality="parameter" variability="fixed"
      description="Yaw-rate sensor: quantisation step (0: none)">
      <Real min="0" unit="rad/s" displayUnit="deg/s" start="8.72664626e-05"/>
    </ScalarVariable>
    <ScalarVariable name="yaw_rate_sensor_range" causality="parameter" variability="fixed"
      description="Yaw-rate sensor: measuring range +- (0: unlimited)">
      <Real min="0" unit="rad/s" displayUnit="deg/s" start="5.235987755982989"/>
    </ScalarVariable>
    <ScalarVariable name="ay_sensor_noise" causality="parameter" variability="fixed"
      description="Lateral accelerometer (CoG): noise standard deviation">
      <Real min="0" unit="m/s2" start="0.0588399"/>
    </ScalarVariable>
    <ScalarVariable name="ay_sensor_bias" causality="parameter" variability="fixed"
      description="Lateral accelerometer (CoG): bias">
      <Real unit="m/s2" start="0.0196133"/>
    </ScalarVariable>
    <ScalarVariable name="ay_sensor_quantum" causality="parameter" variability="fixed"
      description="Lateral accelerometer (CoG): quantisation step (0: none)">
      <Real min="0" unit="m/s2" start="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="ay_sensor_range" causality="parameter" variability="fixed"
      description="Lateral accelerometer (CoG): measuring range +- (0: unlimited)">
      <Real min="0" unit="m/s2" start="17.65197"/>
    </ScalarVariable>
    <ScalarVariable name="ay_front_sensor_noise" causality="parameter" variability="fixed"
      description="Front crosspiece lateral accelerometer: noise standard deviation">
      <Real min="0" unit="m/s2" start="0.03"/>
    </ScalarVariable>
    <ScalarVariable name="ay_front_sensor_bias" causality="parameter" variability="fixed"
      description="Front crosspiece lateral accelerometer: bias">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="ay_front_sensor_quantum" causality="parameter" variability="fixed"
      description="Front crosspiece lateral accelerometer: quantisation step (0: none)">
      <Real min="0" unit="m/s2" start="0.005"/>
    </ScalarVariable>
    <ScalarVariable name="ay_front_sensor_range" causality="parameter" variability="fixed"
      description="Front crosspiece lateral accelerometer: measuring range +- (0: unlimited)">
      <Real min="0" unit="m/s2" start="49.033249999999995"/>
    </ScalarVariable>
    <ScalarVariable name="ay_rear_sensor_noise" causality="parameter" variability="fixed"
      description="Rear crosspiece lateral accelerometer: noise standard deviation">
      <Real min="0" unit="m/s2" start="0.03"/>
    </ScalarVariable>
    <ScalarVariable name="ay_rear_sensor_bias" causality="parameter" variability="fixed"
      description="Rear crosspiece lateral accelerometer: bias">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="ay_rear_sensor_quantum" causality="parameter" variability="fixed"
      description="Rear crosspiece lateral accelerometer: quantisation step (0: none)">
      <Real min="0" unit="m/s2" start="0.005"/>
    </ScalarVariable>
    <ScalarVariable name="ay_rear_sensor_range" causality="parameter" variability="fixed"
      description="Rear crosspiece lateral accelerometer: measuring range +- (0: unlimited)">
      <Real min="0" unit="m/s2" start="49.033249999999995"/>
    </ScalarVariable>
    <ScalarVariable name="ay_front_sensor_offset" causality="parameter" variability="fixed"
      description="Position of the front crosspiece accelerometer ahead of the front axle">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="ay_rear_sensor_offset" causality="parameter" variability="fixed"
      description="Position of the rear crosspiece accelerometer ahead of the rear axle">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="accelerometer_height" causality="parameter" variability="fixed"
      description="Height above the ground (static) of the lateral accelerometers">
      <Real unit="m" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="sideslip_sensor_noise" causality="parameter" variability="fixed"
      description="Optical sideslip sensor: noise standard deviation">
      <Real min="0" unit="rad" displayUnit="deg" start="0.000872664626"/>
    </ScalarVariable>
    <ScalarVariable name="sideslip_sensor_bias" causality="parameter" variability="fixed"
      description="Optical sideslip sensor: bias">
      <Real unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="sideslip_sensor_quantum" causality="parameter" variability="fixed"
      description="Optical sideslip sensor: quantisation step (0: none)">
      <Real min="0" unit="rad" displayUnit="deg" start="0.0001745329252"/>
    </ScalarVariable>
    <ScalarVariable name="sideslip_sensor_range" causality="parameter" variability="fixed"
      description="Optical sideslip sensor: measuring range +- (0: unlimited)">
      <Real min="0" unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="steering_wheel_angle_sensor_noise" causality="parameter" variability="fixed"
      description="Steering-angle sensor: noise standard deviation">
      <Real min="0" unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="steering_wheel_angle_sensor_bias" causality="parameter" variability="fixed"
      description="Steering-angle sensor: bias">
      <Real unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="steering_wheel_angle_sensor_quantum" causality="parameter" variability="fixed"
      description="Steering-angle sensor: quantisation step (0: none)">
      <Real min="0" unit="rad" displayUnit="deg" start="0.0017453292519943296"/>
    </ScalarVariable>
    <ScalarVariable name="steering_wheel_angle_sensor_range" causality="parameter" variability="fixed"
      description="Steering-angle sensor: measuring range +- (0: unlimited)">
      <Real min="0" unit="rad" displayUnit="deg" start="13.61356816555577"/>
    </ScalarVariable>
    <ScalarVariable name="wheel_speed_sensor_noise" causality="parameter" variability="fixed"
      description="ABS wheel-speed sensors: noise standard deviation">
      <Real min="0" unit="rad/s" start="0.02"/>
    </ScalarVariable>
    <ScalarVariable name="wheel_speed_sensor_bias" causality="parameter" variability="fixed"
      description="ABS wheel-speed sensors: bias">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="wheel_speed_sensor_quantum" causality="parameter" variability="fixed"
      description="ABS wheel-speed sensors: quantisation step (0: none)">
      <Real min="0" unit="rad/s" start="0.03"/>
    </ScalarVariable>
    <ScalarVariable name="wheel_speed_sensor_range" causality="parameter" variability="fixed"
      description="ABS wheel-speed sensors: measuring range +- (0: unlimited)">
      <Real min="0" unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="wheel_speed_sensor_lag" causality="parameter" variability="fixed"
      description="ABS wheel-speed sensors: first-order lag of the ECU filter (plus half a tooth period)">
      <Real min="0" unit="s" start="0.005"/>
    </ScalarVariable>
    <ScalarVariable name="wheel_speed_sensor_teeth" causality="parameter" variability="fixed"
      description="ABS tone-wheel teeth (speed from the time between edges adds a lag of half a tooth period; 0: no such lag)">
      <Integer min="0" start="48"/>
    </ScalarVariable>
    <ScalarVariable name="body_accel_sensor_noise" causality="parameter" variability="fixed"
      description="Body vertical accelerometers: noise standard deviation">
      <Real min="0" unit="m/s2" start="0.02"/>
    </ScalarVariable>
    <ScalarVariable name="body_accel_sensor_bias" causality="parameter" variability="fixed"
      description="Body vertical accelerometers: bias">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="body_accel_sensor_quantum" causality="parameter" variability="fixed"
      description="Body vertical accelerometers: quantisation step (0: none)">
      <Real min="0" unit="m/s2" start="0.005"/>
    </ScalarVariable>
    <ScalarVariable name="body_accel_sensor_range" causality="parameter" variability="fixed"
      description="Body vertical accelerometers: measuring range +- (0: unlimited)">
      <Real min="0" unit="m/s2" start="19.6133"/>
    </ScalarVariable>
    <ScalarVariable name="wheel_accel_sensor_noise" causality="parameter" variability="fixed"
      description="Wheel vertical accelerometers: noise standard deviation">
      <Real min="0" unit="m/s2" start="0.2"/>
    </ScalarVariable>
    <ScalarVariable name="wheel_accel_sensor_bias" causality="parameter" variability="fixed"
      description="Wheel vertical accelerometers: bias">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="wheel_accel_sensor_quantum" causality="parameter" variability="fixed"
      description="Wheel vertical accelerometers: quantisation step (0: none)">
      <Real min="0" unit="m/s2" start="0.05"/>
    </ScalarVariable>
    <ScalarVariable name="wheel_accel_sensor_range" causality="parameter" variability="fixed"
      description="Wheel vertical accelerometers: measuring range +- (0: unlimited)">
      <Real min="0" unit="m/s2" start="196.13299999999998"/>
    </ScalarVariable>
    <ScalarVariable name="stroke_sensor_noise" causality="parameter" variability="fixed"
      description="Damper stroke sensors: noise standard deviation">
      <Real min="0" unit="m" start="0.0001"/>
    </ScalarVariable>
    <ScalarVariable name="stroke_sensor_bias" causality="parameter" variability="fixed"
      description="Damper stroke sensors: bias">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="stroke_sensor_quantum" causality="parameter" variability="fixed"
      description="Damper stroke sensors: quantisation step (0: none)">
      <Real min="0" unit="m" start="5e-05"/>
    </ScalarVariable>
    <ScalarVariable name="stroke_sensor_range" causality="parameter" variability="fixed"
      description="Damper stroke sensors: measuring range +- (0: unlimited)">
      <Real min="0" unit="m" start="0.15"/>
    </ScalarVariable>
    <ScalarVariable name="sprung_mass" causality="calculatedParameter" variability="fixed" initial="calculated"
      description="Sprung mass = mass - unsprung masses">
      <Real unit="kg"/>
    </ScalarVariable>
    <ScalarVariable name="sprung_cog_height" causality="calculatedParameter" variability="fixed" initial="calculated"
      description="Height of the sprung-mass centre of gravity">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="roll_axis_height" causality="calculatedParameter" variability="fixed" initial="calculated"
      description="Height of the roll axis under the sprung centre of gravity">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="static_normal_force_front" causality="calculatedParameter" variability="fixed" initial="calculated"
      description="Static normal force per front wheel">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="static_normal_force_rear" causality="calculatedParameter" variability="fixed" initial="calculated"
      description="Static normal force per rear wheel">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="cornering_stiffness_front" causality="calculatedParameter" variability="fixed" initial="calculated"
      description="Front axle (both tyres) cornering stiffness at the static load">
      <Real unit="N/rad"/>
    </ScalarVariable>
    <ScalarVariable name="cornering_stiffness_rear" causality="calculatedParameter" variability="fixed" initial="calculated"
      description="Rear axle (both tyres) cornering stiffness at the static load">
      <Real unit="N/rad"/>
    </ScalarVariable>
    <ScalarVariable name="understeer_gradient" causality="calculatedParameter" variability="fixed" initial="calculated"
      description="Single-track understeer gradient m/L (b/Cf - a/Cr) at the static loads, in rad per m/s2">
      <Real unit="rad.s2/m"/>
    </ScalarVariable>
    <ScalarVariable name="unloaded_radius_fl" causality="calculatedParameter" variability="fixed" initial="calculated"
      description="R_0 of the effective rolling radius law front left: rolling_radius_fl plus the fall of the radius at the static load">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="unloaded_radius_fr" causality="calculatedParameter" variability="fixed" initial="calculated"
      description="R_0 of the effective rolling radius law front right: rolling_radius_fr plus the fall of the radius at the static load">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="unloaded_radius_rl" causality="calculatedParameter" variability="fixed" initial="calculated"
      description="R_0 of the effective rolling radius law rear left: rolling_radius_rl plus the fall of the radius at the static load">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="unloaded_radius_rr" causality="calculatedParameter" variability="fixed" initial="calculated"
      description="R_0 of the effective rolling radius law rear right: rolling_radius_rr plus the fall of the radius at the static load">
      <Real unit="m"/>
    </ScalarVariable>
  </ModelVariables>
</fmiModelDescription>
