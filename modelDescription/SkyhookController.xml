<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="SkyhookController"
  description="Semi-active modal skyhook: heave, roll and pitch velocities (from five accelerometers or from outside) to skyhook forces, allocated to the corners, clipped to the semi-active band and turned into damper currents by the inverse of the plant's damper map">
  <TypeDefinitions>
    <SimpleType name="SkyhookMode" description="What the skyhook controller does">
      <Enumeration>
        <Item name="passive" value="0" description="Passive: every damper at passive_current"/>
        <Item name="accelerometers" value="1" description="Modal skyhook on the five-accelerometer estimate"/>
        <Item name="external" value="2" description="Modal skyhook on the external modal velocities (heave_velocity_in, roll_rate_in, pitch_rate_in; with external_highpass high-passed as the accelerometer estimate)"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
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
    <ScalarVariable name="heave_velocity_used" causality="output" description="Heave velocity the controller uses: the five-accelerometer estimate (modes 0 and 1) or heave_velocity_in (mode 2, high-passed with external_highpass)"><Real unit="m/s"/></ScalarVariable>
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
    <ScalarVariable name="mode" causality="parameter" variability="fixed" description="Passive, modal skyhook on the five-accelerometer estimate, or modal skyhook on the external modal velocities (see SkyhookMode)"><Enumeration declaredType="SkyhookMode" start="1"/></ScalarVariable>
    <ScalarVariable name="c_heave" causality="parameter" variability="fixed" description="Skyhook gain on the heave velocity: F_heave = -c_heave heave_velocity"><Real min="0" unit="N.s/m" start="17000"/></ScalarVariable>
    <ScalarVariable name="c_roll" causality="parameter" variability="fixed" description="Skyhook gain on the roll rate: M_roll = -c_roll roll_rate"><Real min="0" unit="N.m.s/rad" start="6000"/></ScalarVariable>
    <ScalarVariable name="c_pitch" causality="parameter" variability="fixed" description="Skyhook gain on the pitch rate: M_pitch = -c_pitch pitch_rate"><Real min="0" unit="N.m.s/rad" start="30000"/></ScalarVariable>
    <ScalarVariable name="add_heave" causality="parameter" variability="fixed" description="Acceleration-driven damping (ADD) gain on the heave acceleration: F_heave = -add_heave heave_acceleration (the derivative of the heave velocity used, low-passed with acceleration_filter_time_constant), added to the skyhook term or mixed with it (sh_add_crossover)"><Real min="0" unit="kg" start="0"/></ScalarVariable>
    <ScalarVariable name="add_roll" causality="parameter" variability="fixed" description="ADD gain on the roll acceleration: M_roll = -add_roll roll_acceleration"><Real min="0" unit="kg.m2" start="0"/></ScalarVariable>
    <ScalarVariable name="add_pitch" causality="parameter" variability="fixed" description="ADD gain on the pitch acceleration: M_pitch = -add_pitch pitch_acceleration"><Real min="0" unit="kg.m2" start="0"/></ScalarVariable>
    <ScalarVariable name="sh_add_crossover" causality="parameter" variability="fixed" description="Mixed SH-ADD (Savaresi): per mode the skyhook term alone where 2 pi sh_add_crossover |velocity| >= |acceleration| (motion below the crossover), else the ADD term alone; 0: the sum of both terms"><Real min="0" unit="Hz" start="0"/></ScalarVariable>
    <ScalarVariable name="acceleration_filter_time_constant" causality="parameter" variability="fixed" description="Time constant of the low-pass on the modal accelerations of the ADD term (0: none)"><Real min="0" unit="s" start="0.01"/></ScalarVariable>
    <ScalarVariable name="groundhook" causality="parameter" variability="fixed" description="Groundhook gain: each corner force gets groundhook times the unsprung mass's velocity (the body corner velocity from the modal velocities plus the stroke velocity), up positive"><Real min="0" unit="N.s/m" start="0"/></ScalarVariable>
    <ScalarVariable name="stroke_velocity_lead" causality="parameter" variability="fixed" description="Lead against the current's delay (one communication step and the valve's lag): the corner force is clipped to the damper's band, and turned into a current, at the stroke velocity predicted this far ahead from its change over the step (0: the present one)"><Real min="0" unit="s" start="0.012"/></ScalarVariable>
    <ScalarVariable name="stroke_velocity_envelope_time_constant" causality="parameter" variability="fixed" description="The current is set for the envelope of the recent stroke speeds (a peak hold of the predicted stroke speed decaying with this time constant) rather than for the present one, so that a stroke speeding up again before the current has changed does not get more than the demanded force (0: the predicted stroke speed itself)"><Real min="0" unit="s" start="0.035"/></ScalarVariable>
    <ScalarVariable name="velocity_filter_time_constant" causality="parameter" variability="fixed" description="Time constant of the low-pass on the modal velocities of the skyhook term, keeping the damper soft to the road's harshness above the body modes (0: none)"><Real min="0" unit="s" start="0.02"/></ScalarVariable>
    <ScalarVariable name="passive_current" causality="parameter" variability="fixed" description="Current of every damper in mode 0"><Real unit="A" start="0.8"/></ScalarVariable>
    <ScalarVariable name="current_limit_min" causality="parameter" variability="fixed" description="Lowest current commanded (further clipped to the damper map's range)"><Real unit="A" start="0.3"/></ScalarVariable>
    <ScalarVariable name="current_limit_max" causality="parameter" variability="fixed" description="Highest current commanded (further clipped to the damper map's range)"><Real unit="A" start="1.6"/></ScalarVariable>
    <ScalarVariable name="current_rate_max" causality="parameter" variability="fixed" description="Rate limit of the current command (0: none)"><Real min="0" unit="A/s" start="0"/></ScalarVariable>
    <ScalarVariable name="integrator_time_constant" causality="parameter" variability="fixed" description="Five-accelerometer estimate: time constant of the leaky integrators from accelerations to velocities (high-pass at 1/(2 pi tau), 0.2 Hz by default); in mode 2 with external_highpass, the same high-pass on the external velocities"><Real min="0" minExclusive="true" unit="s" start="0.8"/></ScalarVariable>
    <ScalarVariable name="external_highpass" causality="parameter" variability="fixed" description="Mode 2: the external modal velocities pass the same high-pass as the five-accelerometer estimate (the leaky integrators' band, integrator_time_constant), started at rest on the inputs of the first step, so the control law sees either source in one band and no constant offset of the external estimate; false: used as they come"><Boolean start="true"/></ScalarVariable>
    <ScalarVariable name="stroke_derivative_time_constant" causality="parameter" variability="fixed" description="Time constant of the filtered derivative of the strokes"><Real min="0" minExclusive="true" unit="s" start="0.005"/></ScalarVariable>
    <ScalarVariable name="stroke_tracker_acceleration" causality="parameter" variability="fixed" description="Stroke velocities by an alpha-beta tracker per stroke (the steady-state Kalman filter of a white-noise acceleration model): standard deviation of the stroke acceleration over a step; 0: the filtered backward difference (stroke_derivative_time_constant)"><Real min="0" unit="m/s2" start="0"/></ScalarVariable>
    <ScalarVariable name="stroke_tracker_noise" causality="parameter" variability="fixed" description="Stroke-velocity tracker: standard deviation of the stroke sensors' noise, quantisation included"><Real min="0" minExclusive="true" unit="m" start="0.000101"/></ScalarVariable>
    <ScalarVariable name="complementary_time_constant" causality="parameter" variability="fixed" description="Mode 1: time constant of the complementary filter joining the front stroke-velocity from the accelerometers (fast) to the stroke derivative (slow)"><Real min="0" minExclusive="true" unit="s" start="0.05"/></ScalarVariable>
    <!-- parameters: geometry -->
    <ScalarVariable name="lf" causality="parameter" variability="fixed" description="Distance from the body centre of gravity to the front axle (front dampers and accelerometers)"><Real min="0" minExclusive="true" unit="m" start="1.04"/></ScalarVariable>
    <ScalarVariable name="lr" causality="parameter" variability="fixed" description="Distance from the body centre of gravity to the rear axle (rear dampers and accelerometer)"><Real min="0" minExclusive="true" unit="m" start="1.56"/></ScalarVariable>
    <ScalarVariable name="track_front" causality="parameter" variability="fixed" description="Front track: lateral distance of the front dampers and accelerometers"><Real min="0" minExclusive="true" unit="m" start="1.5"/></ScalarVariable>
    <ScalarVariable name="track_rear" causality="parameter" variability="fixed" description="Rear track: lateral distance of the rear dampers and accelerometer"><Real min="0" minExclusive="true" unit="m" start="1.48"/></ScalarVariable>
    <!-- parameters: the damper map, shared with the VehiclePlant (damper_map.xml) -->
    <ParameterGroup ref="damper_map"/>
  </ModelVariables>
</fmiModelDescription>
