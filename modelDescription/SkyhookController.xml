<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="SkyhookController"
  description="Semi-active modal skyhook: heave, roll and pitch velocities (from five accelerometers or from outside) to skyhook forces, allocated to the corners, clipped to the semi-active band and turned into damper currents by the inverse of the plant's damper map"
  author="vsensor" version="0.1.0">
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.002"/>
  <ModelVariables>
    <!-- inputs -->
    <ScalarVariable name="heave_velocity_in" causality="input" description="Heave velocity of the body from outside (e.g. the ModalVelocityObserver), up positive; used in mode 2"><Real unit="m/s" start="0"/></ScalarVariable>
    <ScalarVariable name="roll_rate_in" causality="input" description="Roll rate of the body from outside, positive left side up; used in mode 2"><Real unit="rad/s" start="0"/></ScalarVariable>
    <ScalarVariable name="pitch_rate_in" causality="input" description="Pitch rate of the body from outside, positive nose down; used in mode 2"><Real unit="rad/s" start="0"/></ScalarVariable>
    <ScalarVariable name="body_accel_fl" causality="input" description="Vertical body acceleration above the front left wheel, gravity removed, up positive"><Real unit="m/s2" start="0"/></ScalarVariable>
    <ScalarVariable name="body_accel_fr" causality="input" description="Vertical body acceleration above the front right wheel, gravity removed, up positive"><Real unit="m/s2" start="0"/></ScalarVariable>
    <ScalarVariable name="body_accel_rl" causality="input" description="Vertical body acceleration above the rear left wheel, gravity removed, up positive"><Real unit="m/s2" start="0"/></ScalarVariable>
    <ScalarVariable name="wheel_accel_fl" causality="input" description="Vertical acceleration of the front left unsprung mass, gravity removed, up positive"><Real unit="m/s2" start="0"/></ScalarVariable>
    <ScalarVariable name="wheel_accel_fr" causality="input" description="Vertical acceleration of the front right unsprung mass, gravity removed, up positive"><Real unit="m/s2" start="0"/></ScalarVariable>
    <ScalarVariable name="stroke_fl" causality="input" description="Damper stroke front left, compression positive"><Real unit="m" start="0"/></ScalarVariable>
    <ScalarVariable name="stroke_fr" causality="input" description="Damper stroke front right, compression positive"><Real unit="m" start="0"/></ScalarVariable>
    <ScalarVariable name="stroke_rl" causality="input" description="Damper stroke rear left, compression positive"><Real unit="m" start="0"/></ScalarVariable>
    <ScalarVariable name="stroke_rr" causality="input" description="Damper stroke rear right, compression positive"><Real unit="m" start="0"/></ScalarVariable>
    <!-- outputs -->
    <ScalarVariable name="damper_current_fl" causality="output" description="Damper valve current command front left"><Real unit="A"/></ScalarVariable>
    <ScalarVariable name="damper_current_fr" causality="output" description="Damper valve current command front right"><Real unit="A"/></ScalarVariable>
    <ScalarVariable name="damper_current_rl" causality="output" description="Damper valve current command rear left"><Real unit="A"/></ScalarVariable>
    <ScalarVariable name="damper_current_rr" causality="output" description="Damper valve current command rear right"><Real unit="A"/></ScalarVariable>
    <ScalarVariable name="heave_velocity_used" causality="output" description="Heave velocity the controller uses: the five-accelerometer estimate (modes 0 and 1) or heave_velocity_in (mode 2)"><Real unit="m/s"/></ScalarVariable>
    <ScalarVariable name="roll_rate_used" causality="output" description="Roll rate the controller uses (as heave_velocity_used)"><Real unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="pitch_rate_used" causality="output" description="Pitch rate the controller uses (as heave_velocity_used)"><Real unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="stroke_velocity_fl" causality="output" description="Estimated stroke velocity front left, compression positive (filtered stroke derivative; mode 1 front corners: complemented by the accelerometers)"><Real unit="m/s"/></ScalarVariable>
    <ScalarVariable name="stroke_velocity_fr" causality="output" description="Estimated stroke velocity front right, compression positive (filtered stroke derivative; mode 1 front corners: complemented by the accelerometers)"><Real unit="m/s"/></ScalarVariable>
    <ScalarVariable name="stroke_velocity_rl" causality="output" description="Estimated stroke velocity rear left, compression positive (filtered stroke derivative; mode 1 front corners: complemented by the accelerometers)"><Real unit="m/s"/></ScalarVariable>
    <ScalarVariable name="stroke_velocity_rr" causality="output" description="Estimated stroke velocity rear right, compression positive (filtered stroke derivative; mode 1 front corners: complemented by the accelerometers)"><Real unit="m/s"/></ScalarVariable>
    <ScalarVariable name="force_target_fl" causality="output" description="Damper force the current is set for, front left: the skyhook corner force clipped to the band the damper can give at its stroke velocity (sign of the stroke velocity, compression positive); in mode 0 the passive force"><Real unit="N"/></ScalarVariable>
    <ScalarVariable name="force_target_fr" causality="output" description="Damper force the current is set for, front right: the skyhook corner force clipped to the band the damper can give at its stroke velocity (sign of the stroke velocity, compression positive); in mode 0 the passive force"><Real unit="N"/></ScalarVariable>
    <ScalarVariable name="force_target_rl" causality="output" description="Damper force the current is set for, rear left: the skyhook corner force clipped to the band the damper can give at its stroke velocity (sign of the stroke velocity, compression positive); in mode 0 the passive force"><Real unit="N"/></ScalarVariable>
    <ScalarVariable name="force_target_rr" causality="output" description="Damper force the current is set for, rear right: the skyhook corner force clipped to the band the damper can give at its stroke velocity (sign of the stroke velocity, compression positive); in mode 0 the passive force"><Real unit="N"/></ScalarVariable>
    <!-- parameters: control -->
    <ScalarVariable name="mode" causality="parameter" variability="fixed" description="0 passive at passive_current; 1 modal skyhook on the five-accelerometer estimate; 2 modal skyhook on the external modal velocities (heave_velocity_in, roll_rate_in, pitch_rate_in)"><Integer start="1"/></ScalarVariable>
    <ScalarVariable name="c_heave" causality="parameter" variability="fixed" description="Skyhook gain on the heave velocity: F_heave = -c_heave heave_velocity"><Real unit="N.s/m" start="8000"/></ScalarVariable>
    <ScalarVariable name="c_roll" causality="parameter" variability="fixed" description="Skyhook gain on the roll rate: M_roll = -c_roll roll_rate"><Real unit="N.m.s/rad" start="3000"/></ScalarVariable>
    <ScalarVariable name="c_pitch" causality="parameter" variability="fixed" description="Skyhook gain on the pitch rate: M_pitch = -c_pitch pitch_rate"><Real unit="N.m.s/rad" start="12000"/></ScalarVariable>
    <ScalarVariable name="passive_current" causality="parameter" variability="fixed" description="Current of every damper in mode 0"><Real unit="A" start="0.8"/></ScalarVariable>
    <ScalarVariable name="current_limit_min" causality="parameter" variability="fixed" description="Lowest current commanded (further clipped to the damper map's range)"><Real unit="A" start="0.3"/></ScalarVariable>
    <ScalarVariable name="current_limit_max" causality="parameter" variability="fixed" description="Highest current commanded (further clipped to the damper map's range)"><Real unit="A" start="1.6"/></ScalarVariable>
    <ScalarVariable name="current_rate_max" causality="parameter" variability="fixed" description="Rate limit of the current command (0: none)"><Real unit="A/s" start="100"/></ScalarVariable>
    <ScalarVariable name="integrator_time_constant" causality="parameter" variability="fixed" description="Five-accelerometer estimate: time constant of the leaky integrators from accelerations to velocities (high-pass at 1/(2 pi tau), 0.2 Hz by default)"><Real unit="s" start="0.8"/></ScalarVariable>
    <ScalarVariable name="stroke_derivative_time_constant" causality="parameter" variability="fixed" description="Time constant of the filtered derivative of the strokes"><Real unit="s" start="0.005"/></ScalarVariable>
    <ScalarVariable name="complementary_time_constant" causality="parameter" variability="fixed" description="Mode 1: time constant of the complementary filter joining the front stroke-velocity from the accelerometers (fast) to the stroke derivative (slow)"><Real unit="s" start="0.05"/></ScalarVariable>
    <!-- parameters: geometry -->
    <ScalarVariable name="lf" causality="parameter" variability="fixed" description="Distance from the body centre of gravity to the front axle (front dampers and accelerometers)"><Real unit="m" start="1.04"/></ScalarVariable>
    <ScalarVariable name="lr" causality="parameter" variability="fixed" description="Distance from the body centre of gravity to the rear axle (rear dampers and accelerometer)"><Real unit="m" start="1.56"/></ScalarVariable>
    <ScalarVariable name="track_front" causality="parameter" variability="fixed" description="Front track: lateral distance of the front dampers and accelerometers"><Real unit="m" start="1.5"/></ScalarVariable>
    <ScalarVariable name="track_rear" causality="parameter" variability="fixed" description="Rear track: lateral distance of the rear dampers and accelerometer"><Real unit="m" start="1.48"/></ScalarVariable>
    <!-- parameters: the damper map (vs_damper; the same defaults as the VehiclePlant's) -->
    <ScalarVariable name="damper_current_min" causality="parameter" variability="fixed" description="Softest damper current"><Real unit="A" start="0.3"/></ScalarVariable>
    <ScalarVariable name="damper_current_max" causality="parameter" variability="fixed" description="Hardest damper current"><Real unit="A" start="1.6"/></ScalarVariable>
    <ScalarVariable name="damper_reference_velocity" causality="parameter" variability="fixed" description="Stroke speed at which the damper forces below are given"><Real unit="m/s" start="0.5"/></ScalarVariable>
    <ScalarVariable name="damper_force_soft_rebound" causality="parameter" variability="fixed" description="Rebound force at the reference speed, softest current"><Real unit="N" start="1000"/></ScalarVariable>
    <ScalarVariable name="damper_force_hard_rebound" causality="parameter" variability="fixed" description="Rebound force at the reference speed, hardest current"><Real unit="N" start="4000"/></ScalarVariable>
    <ScalarVariable name="damper_force_soft_compression" causality="parameter" variability="fixed" description="Compression force at the reference speed, softest current"><Real unit="N" start="500"/></ScalarVariable>
    <ScalarVariable name="damper_force_hard_compression" causality="parameter" variability="fixed" description="Compression force at the reference speed, hardest current"><Real unit="N" start="1800"/></ScalarVariable>
    <ScalarVariable name="damper_knee_velocity" causality="parameter" variability="fixed" description="Knee of the digressive damper curve"><Real unit="m/s" start="0.15"/></ScalarVariable>
    <ScalarVariable name="damper_digressivity" causality="parameter" variability="fixed" description="High-speed / low-speed damper slope ratio, in (0, 1]"><Real unit="1" start="0.5"/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>
