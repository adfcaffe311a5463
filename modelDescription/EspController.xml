<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="EspController"
  description="Yaw stability control (ESP): reference yaw rate from a single-track model, PI yaw-moment control with a dead band and activation hysteresis, differential braking, and a yaw-rate sensor monitor with limp-home on the virtual sensor">
  <TypeDefinitions>
    <SimpleType name="MonitorReference" description="Signal the sensor monitor compares the yaw-rate sensor with">
      <Enumeration>
        <Item name="virtual" value="0" description="yaw_rate_virtual, the virtual sensor"/>
        <Item name="kinematic" value="1" description="The kinematic yaw rate from the rear wheel speeds, corrected for load transfer (yaw_rate_kinematic_corrected), while the rear wheels roll freely"/>
        <Item name="lateral_acceleration" value="2" description="ay_reference_factor ay_sensor / v"/>
        <Item name="kinematic_and_lateral_acceleration" value="3" description="Both: a residual fault only while the sensor disagrees with the corrected kinematic yaw rate and with ay_reference_factor ay_sensor / v; while only the stability control brakes a rear wheel, with the latter alone (see residual_threshold_ay_rate)"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="YawRateSource" description="Yaw rate the ESP controller uses">
      <Enumeration>
        <Item name="sensor" value="0" description="The yaw-rate sensor"/>
        <Item name="virtual" value="1" description="The virtual sensor (yaw_rate_virtual)"/>
        <Item name="auto" value="2" description="The sensor, falling back (latched limp_home) to the virtual sensor when the monitor declares the sensor faulty"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.002"/>
  <ModelVariables>
    <!-- inputs -->
    <ScalarVariable name="steering_wheel_angle" causality="input" description="Steering-wheel angle, positive to the left"><Real unit="rad" start="0"/></ScalarVariable>
    <ScalarVariable name="wheel_speed_fl" causality="input" description="Wheel speed, front left"><Real unit="rad/s" start="0"/></ScalarVariable>
    <ScalarVariable name="wheel_speed_fr" causality="input" description="Wheel speed, front right"><Real unit="rad/s" start="0"/></ScalarVariable>
    <ScalarVariable name="wheel_speed_rl" causality="input" description="Wheel speed, rear left"><Real unit="rad/s" start="0"/></ScalarVariable>
    <ScalarVariable name="wheel_speed_rr" causality="input" description="Wheel speed, rear right"><Real unit="rad/s" start="0"/></ScalarVariable>
    <ScalarVariable name="yaw_rate_sensor" causality="input" description="Yaw rate measured by the yaw-rate sensor, positive to the left"><Real unit="rad/s" start="0"/></ScalarVariable>
    <ScalarVariable name="yaw_rate_virtual" causality="input" description="Yaw rate from the virtual sensor (YawRateObserver)"><Real unit="rad/s" start="0"/></ScalarVariable>
    <ScalarVariable name="ay_sensor" causality="input" description="Lateral acceleration at the centre of gravity (monitor reference 2: yaw rate ay / v)"><Real unit="m/s2" start="0"/></ScalarVariable>
    <ScalarVariable name="brake_demand" causality="input" description="Total driver brake torque"><Real unit="N.m" start="0"/></ScalarVariable>
    <ScalarVariable name="yaw_rate_sensor_valid" causality="input" description="Signal qualifier sent with yaw_rate_sensor (as on CAN): false while the sensor reports its value lost or implausible; the monitor then declares the sensor faulty within one sample (fault_code 8)"><Boolean start="true"/></ScalarVariable>
    <ScalarVariable name="drive_torque_request" causality="input" description="The driver's drive torque request, front axle total (traction control passes it on to drive_torque, reduced while a driven wheel spins)"><Real unit="N.m" start="0"/></ScalarVariable>
    <ScalarVariable name="monitor_reset" causality="input" description="While true, the sensor monitor is reset and the limp-home latch released"><Boolean start="false"/></ScalarVariable>
    <!-- outputs -->
    <ScalarVariable name="brake_torque_fl" causality="output" description="Brake torque, front left: the driver's demand split by brake_balance plus stability braking"><Real unit="N.m"/></ScalarVariable>
    <ScalarVariable name="brake_torque_fr" causality="output" description="Brake torque, front right"><Real unit="N.m"/></ScalarVariable>
    <ScalarVariable name="brake_torque_rl" causality="output" description="Brake torque, rear left"><Real unit="N.m"/></ScalarVariable>
    <ScalarVariable name="brake_torque_rr" causality="output" description="Brake torque, rear right"><Real unit="N.m"/></ScalarVariable>
    <ScalarVariable name="yaw_moment_demand" causality="output" description="Corrective yaw moment demanded, positive to the left (0 while the controller is not active)"><Real unit="N.m"/></ScalarVariable>
    <ScalarVariable name="yaw_rate_reference" causality="output" description="Reference yaw rate: v delta / (L + K_us v^2), limited to +-mu_estimate g / v, through a first-order lag of reference_time_constant"><Real unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="yaw_rate_used" causality="output" description="Yaw rate the controller uses: the sensor, the virtual sensor, or (yaw_rate_source 2) the sensor until limp_home"><Real unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="drive_torque" causality="output" description="Drive torque to the front axle, total: drive_torque_request less the traction control's reduction"><Real unit="N.m"/></ScalarVariable>
    <ScalarVariable name="asr_active" causality="output" description="True while traction control reduces the drive torque or brakes a driven wheel"><Boolean/></ScalarVariable>
    <ScalarVariable name="drive_slip_fl" causality="output" description="Drive slip front left, (w R - v) / max(v, 1 m/s), v the vehicle speed from the rear wheels"><Real unit="1"/></ScalarVariable>
    <ScalarVariable name="drive_slip_fr" causality="output" description="Drive slip front right"><Real unit="1"/></ScalarVariable>
    <ScalarVariable name="asr_brake_torque_fl" causality="output" description="Traction control's brake torque on the spinning front-left wheel (included in brake_torque_fl)"><Real unit="N.m"/></ScalarVariable>
    <ScalarVariable name="asr_brake_torque_fr" causality="output" description="Traction control's brake torque on the spinning front-right wheel (included in brake_torque_fr)"><Real unit="N.m"/></ScalarVariable>
    <ScalarVariable name="abs_active" causality="output" description="True while the anti-lock braking releases a wheel's brake torque"><Boolean/></ScalarVariable>
    <ScalarVariable name="esp_active" causality="output" description="True while the yaw-moment controller is active (stability braking)"><Boolean/></ScalarVariable>
    <ScalarVariable name="sensor_fault" causality="output" description="True while the monitor finds the yaw-rate sensor faulty (debounced; clears when the fault goes away)"><Boolean/></ScalarVariable>
    <ScalarVariable name="limp_home" causality="output" description="Latched with yaw_rate_source 2 when sensor_fault first rises: yaw_rate_used is then the virtual sensor until monitor_reset or fmi2Reset"><Boolean/></ScalarVariable>
    <ScalarVariable name="vehicle_speed" causality="output" description="Vehicle speed estimated from the wheel speeds: the rear (non-driven) wheels' mean, or while braking the fastest wheel (of the rear two while a drive torque is requested)"><Real unit="m/s"/></ScalarVariable>
    <ScalarVariable name="yaw_rate_kinematic" causality="output" description="Kinematic yaw rate from the rear wheels, rolling_radius (w_rr - w_rl) / track_rear"><Real unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="yaw_rate_residual" causality="output" description="Yaw-rate sensor minus the monitor's reference signal (see monitor_reference; kinematic_and_lateral_acceleration: the kinematic one), through the lag residual_filter_time_constant"><Real unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="yaw_rate_kinematic_corrected" causality="output" description="Kinematic yaw rate corrected for the rolling radii under load transfer: yaw_rate_kinematic - v ay (kinematic_ay_correction + kinematic_ay_correction_cubic ay^2) / track_rear, ay = ay_sensor"><Real unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="yaw_rate_noise" causality="output" description="Monitor: the yaw-rate sensor's sample-to-sample steps beyond yaw_acceleration_max times the step, through the lag noise_time_constant"><Real unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="fault_code" causality="output" description="Conditions the monitor currently sees, a sum of: 1 not finite or out of range, 2 stuck, 4 residual beyond the threshold, 8 qualifier invalid (yaw_rate_sensor_valid false), 16 noise (yaw_rate_noise beyond noise_threshold)"><Integer/></ScalarVariable>
    <!-- parameters: function -->
    <ScalarVariable name="enabled" causality="parameter" variability="fixed" description="Stability control on; false: the brake torques are the driver's demand only (the monitor still runs)"><Boolean start="true"/></ScalarVariable>
    <ScalarVariable name="yaw_rate_source" causality="parameter" variability="fixed" description="Yaw rate for the controller (see YawRateSource): the sensor, the virtual sensor, or auto: the sensor, falling back (latched limp_home) to the virtual sensor when the monitor declares the sensor faulty"><Enumeration declaredType="YawRateSource" start="0"/></ScalarVariable>
    <!-- parameters: vehicle -->
    <ScalarVariable name="steering_ratio" causality="parameter" variability="fixed" description="Steering-wheel angle over road-wheel angle"><Real min="0" minExclusive="true" unit="1" start="15"/></ScalarVariable>
    <ScalarVariable name="wheelbase" causality="parameter" variability="fixed" description="Wheelbase L of the reference model"><Real min="0" minExclusive="true" unit="m" start="2.6"/></ScalarVariable>
    <ScalarVariable name="track" causality="parameter" variability="fixed" description="Track width: lever arm t/2 of a braked wheel's force about the centre of gravity"><Real min="0" minExclusive="true" unit="m" start="1.5"/></ScalarVariable>
    <ScalarVariable name="track_rear" causality="parameter" variability="fixed" description="Rear track width, for the kinematic yaw rate"><Real min="0" minExclusive="true" unit="m" start="1.48"/></ScalarVariable>
    <ScalarVariable name="understeer_gradient" causality="parameter" variability="fixed" description="Understeer gradient K_us of the reference model [rad/(m/s2)]; the default is m/L (lr/C_f - lf/C_r) of the VehiclePlant defaults"><Real min="0" unit="rad.s2/m" start="0.0029"/></ScalarVariable>
    <ScalarVariable name="rolling_radius" causality="parameter" variability="fixed" description="Effective rolling radius of the wheels (speed and kinematic yaw rate from wheel speeds; brake torque from brake force)"><Real min="0" minExclusive="true" unit="m" start="0.3"/></ScalarVariable>
    <ScalarVariable name="reference_time_constant" causality="parameter" variability="fixed" description="First-order lag of the reference yaw rate, standing for the car's yaw response time (0: the steady-state reference itself)"><Real min="0" unit="s" start="0.1"/></ScalarVariable>
    <ScalarVariable name="mu_estimate" causality="parameter" variability="fixed" description="Tyre-road friction assumed by the reference model: |yaw_rate_reference| is limited to mu_estimate g / v"><Real min="0" minExclusive="true" unit="1" start="1"/></ScalarVariable>
    <!-- parameters: controller -->
    <ScalarVariable name="yaw_kp" causality="parameter" variability="fixed" description="Yaw-moment controller: proportional gain on the yaw-rate error beyond the dead band"><Real min="0" unit="N.m.s/rad" start="10000"/></ScalarVariable>
    <ScalarVariable name="yaw_ki" causality="parameter" variability="fixed" description="Yaw-moment controller: integral gain (the integral is reset when the controller deactivates)"><Real min="0" unit="N.m/rad" start="20000"/></ScalarVariable>
    <ScalarVariable name="dead_band" causality="parameter" variability="fixed" description="Yaw-rate error ignored by the controller: it acts on sign(e) max(|e| - dead_band, 0)"><Real min="0" unit="rad/s" start="0.035" displayUnit="deg/s"/></ScalarVariable>
    <ScalarVariable name="activation_threshold" causality="parameter" variability="fixed" description="The controller activates when |yaw-rate error| exceeds this"><Real min="0" unit="rad/s" start="0.05" displayUnit="deg/s"/></ScalarVariable>
    <ScalarVariable name="deactivation_threshold" causality="parameter" variability="fixed" description="The controller deactivates when |yaw-rate error| falls below this (hysteresis: at most activation_threshold)"><Real min="0" unit="rad/s" start="0.035" displayUnit="deg/s"/></ScalarVariable>
    <ScalarVariable name="abs_enabled" causality="parameter" variability="fixed" description="Anti-lock braking on the brake torques (driver and stability braking); active above min_speed"><Boolean start="true"/></ScalarVariable>
    <ScalarVariable name="abs_slip_release" causality="parameter" variability="fixed" description="Anti-lock braking: a wheel whose longitudinal slip (v - w R) / v exceeds this is released"><Real min="0" minExclusive="true" unit="1" start="0.15"/></ScalarVariable>
    <ScalarVariable name="abs_slip_apply" causality="parameter" variability="fixed" description="Anti-lock braking: the brake torque of a released wheel is re-applied once its slip is below this"><Real min="0" unit="1" start="0.08"/></ScalarVariable>
    <ScalarVariable name="abs_release_rate" causality="parameter" variability="fixed" description="Anti-lock braking: rate at which the share of brake torque let through falls while a wheel is released"><Real min="0" minExclusive="true" unit="1/s" start="25"/></ScalarVariable>
    <ScalarVariable name="abs_apply_rate" causality="parameter" variability="fixed" description="Anti-lock braking: rate at which the share of brake torque let through rises again"><Real min="0" minExclusive="true" unit="1/s" start="5"/></ScalarVariable>
    <ScalarVariable name="min_speed" causality="parameter" variability="fixed" description="No stability braking below this vehicle speed"><Real min="0" unit="m/s" start="5"/></ScalarVariable>
    <ScalarVariable name="yaw_moment_max" causality="parameter" variability="fixed" description="Largest corrective yaw moment"><Real min="0" unit="N.m" start="5000"/></ScalarVariable>
    <ScalarVariable name="brake_torque_max" causality="parameter" variability="fixed" description="Largest brake torque on one wheel (driver plus stability braking)"><Real min="0" unit="N.m" start="3000"/></ScalarVariable>
    <ScalarVariable name="brake_balance" causality="parameter" variability="fixed" description="Share of the driver's brake demand on the front axle (split equally left and right)"><Real min="0" max="1" unit="1" start="0.65"/></ScalarVariable>
    <ScalarVariable name="braking_threshold" causality="parameter" variability="fixed" description="Driver brake demand above which the car counts as braking (vehicle speed from the faster rear wheel)"><Real min="0" unit="N.m" start="10"/></ScalarVariable>
    <!-- parameters: traction control (front-wheel drive) -->
    <ScalarVariable name="asr_enabled" causality="parameter" variability="fixed" description="Traction control on: drive-torque reduction on the driven wheels' slip, and braking of a spinning driven wheel; false: drive_torque = drive_torque_request"><Boolean start="true"/></ScalarVariable>
    <ScalarVariable name="asr_slip_target" causality="parameter" variability="fixed" description="Traction control: the drive torque is reduced while the less-slipping driven wheel's drive slip exceeds this"><Real min="0" minExclusive="true" unit="1" start="0.05"/></ScalarVariable>
    <ScalarVariable name="asr_torque_kp" causality="parameter" variability="fixed" description="Traction control: proportional gain of the drive-torque reduction on the slip beyond asr_slip_target"><Real min="0" unit="N.m" start="15000"/></ScalarVariable>
    <ScalarVariable name="asr_torque_ki" causality="parameter" variability="fixed" description="Traction control: integral gain of the drive-torque reduction (the integral stays within [0, drive_torque_request])"><Real min="0" unit="N.m/s" start="40000"/></ScalarVariable>
    <ScalarVariable name="asr_brake_slip" causality="parameter" variability="fixed" description="Traction control: a driven wheel whose drive slip exceeds this, and that of the other driven wheel by asr_brake_slip_difference, is braked (split friction: the spinning wheel is held so that the other one drives)"><Real min="0" minExclusive="true" unit="1" start="0.07"/></ScalarVariable>
    <ScalarVariable name="asr_brake_slip_difference" causality="parameter" variability="fixed" description="Traction control: a driven wheel is braked only while its drive slip exceeds the other driven wheel's by more than this (on even friction the drive torque alone is reduced)"><Real min="0" unit="1" start="0.05"/></ScalarVariable>
    <ScalarVariable name="asr_brake_kp" causality="parameter" variability="fixed" description="Traction control: proportional gain of a spinning wheel's brake torque on its slip beyond asr_brake_slip"><Real min="0" unit="N.m" start="20000"/></ScalarVariable>
    <ScalarVariable name="asr_brake_ki" causality="parameter" variability="fixed" description="Traction control: integral gain of a spinning wheel's brake torque (the integral stays within [0, asr_brake_torque_max])"><Real min="0" unit="N.m/s" start="80000"/></ScalarVariable>
    <ScalarVariable name="asr_brake_torque_max" causality="parameter" variability="fixed" description="Traction control: largest brake torque on a spinning driven wheel"><Real min="0" unit="N.m" start="1500"/></ScalarVariable>
    <!-- parameters: sensor monitor -->
    <ScalarVariable name="monitor_reference" causality="parameter" variability="fixed" description="Signal the yaw-rate sensor is compared with (see MonitorReference): yaw_rate_virtual, the kinematic yaw rate from the rear wheels, or ay_sensor / v"><Enumeration declaredType="MonitorReference" start="0"/></ScalarVariable>
    <ScalarVariable name="sensor_range" causality="parameter" variability="fixed" description="A yaw-rate sensor reading with |r| at or beyond this counts as out of range (the sensor's measuring range)"><Real min="0" minExclusive="true" unit="rad/s" start="5.235987755982989" displayUnit="deg/s"/></ScalarVariable>
    <ScalarVariable name="residual_threshold" causality="parameter" variability="fixed" description="Monitor: |sensor - reference| (filtered) beyond this plus residual_threshold_ay |ay_sensor| counts as a residual fault"><Real min="0" minExclusive="true" unit="rad/s" start="0.06" displayUnit="deg/s"/></ScalarVariable>
    <ScalarVariable name="residual_threshold_ay" causality="parameter" variability="fixed" description="Monitor: rise of the residual threshold per unit |ay_sensor| (the references' errors grow with the lateral acceleration)"><Real min="0" unit="s" start="0.003"/></ScalarVariable>
    <ScalarVariable name="residual_threshold_ay_rate" causality="parameter" variability="fixed" description="Monitor, mode kinematic_and_lateral_acceleration while the kinematic reference is not trusted (stability braking of a rear wheel): rise of the threshold of the lateral-acceleration reference used alone per m/s3 of ay activity (the decaying peak of the rate of the lagged ay_sensor)"><Real min="0" unit="s2/m" start="0.01"/></ScalarVariable>
    <ScalarVariable name="ay_activity_filter_time" causality="parameter" variability="fixed" description="Monitor: lag on ay_sensor before its rate is taken for the ay activity"><Real min="0" unit="s" start="0.1"/></ScalarVariable>
    <ScalarVariable name="ay_activity_time" causality="parameter" variability="fixed" description="Monitor: time constant of the decay of the ay activity"><Real min="0" minExclusive="true" unit="s" start="0.2"/></ScalarVariable>
    <ScalarVariable name="residual_filter_time_constant" causality="parameter" variability="fixed" description="Monitor: first-order lag on each residual (wheel-speed and accelerometer noise on rough roads)"><Real min="0" unit="s" start="0.02"/></ScalarVariable>
    <ScalarVariable name="kinematic_ay_correction" causality="parameter" variability="fixed" description="Monitor: relative rolling-radius difference of the rear wheels (inner minus outer) per unit lateral acceleration, from load transfer (the default fits the VehiclePlant defaults in a steady-state circle)"><Real unit="s2/m" start="0.00112"/></ScalarVariable>
    <ScalarVariable name="kinematic_ay_correction_cubic" causality="parameter" variability="fixed" description="Monitor: cubic term of the same, per ay^3"><Real unit="s6/m3" start="7.2e-06"/></ScalarVariable>
    <ScalarVariable name="kinematic_ay_max" causality="parameter" variability="fixed" description="Monitor: beyond this |ay_sensor| the kinematic reference is not trusted (an inner rear wheel may lift)"><Real min="0" minExclusive="true" unit="m/s2" start="7.5"/></ScalarVariable>
    <ScalarVariable name="kinematic_hold_time" causality="parameter" variability="fixed" description="Monitor: the kinematic reference is trusted again this long after the rear wheels roll freely again (no driver braking, no anti-lock or stability braking on a rear wheel) and |ay_sensor| is back within kinematic_ay_max"><Real min="0" unit="s" start="0.3"/></ScalarVariable>
    <ScalarVariable name="ay_reference_factor" causality="parameter" variability="fixed" description="Monitor: the lateral-acceleration reference is this times ay_sensor / v (the body-mounted sensor tilts with the roll and reads about 9 % above v r in a steady turn with the VehiclePlant defaults)"><Real min="0" minExclusive="true" unit="1" start="0.919"/></ScalarVariable>
    <ScalarVariable name="yaw_acceleration_max" causality="parameter" variability="fixed" description="Monitor, noise check: largest physical yaw acceleration; sample-to-sample steps of the sensor beyond this times the step count as noise"><Real min="0" unit="rad/s2" start="8"/></ScalarVariable>
    <ScalarVariable name="noise_threshold" causality="parameter" variability="fixed" description="Monitor, noise check: yaw_rate_noise beyond this counts as a noise fault"><Real min="0" minExclusive="true" unit="rad/s" start="0.02" displayUnit="deg/s"/></ScalarVariable>
    <ScalarVariable name="noise_time_constant" causality="parameter" variability="fixed" description="Monitor, noise check: first-order lag averaging the excess steps"><Real min="0" unit="s" start="0.05"/></ScalarVariable>
    <ScalarVariable name="stuck_tolerance" causality="parameter" variability="fixed" description="Monitor: the sensor counts as stuck while it stays within this of one value..."><Real min="0" unit="rad/s" start="0.001" displayUnit="deg/s"/></ScalarVariable>
    <ScalarVariable name="stuck_excitation" causality="parameter" variability="fixed" description="...while the reference signal moves over a range wider than this"><Real min="0" minExclusive="true" unit="rad/s" start="0.05" displayUnit="deg/s"/></ScalarVariable>
    <ScalarVariable name="debounce_time" causality="parameter" variability="fixed" description="Monitor: a condition must persist this long to raise sensor_fault (up/down counter: time with the condition counts up, time without it counts down)"><Real min="0" minExclusive="true" unit="s" start="0.05"/></ScalarVariable>
    <ScalarVariable name="monitor_min_speed" causality="parameter" variability="fixed" description="Monitor: the stuck and residual checks run above this vehicle speed only (the range check always)"><Real min="0" unit="m/s" start="3"/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>
