<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Driver"
  description="Scenario playback (steering, speed target, brake) with a PI speed controller, an optional pure-pursuit path follower, and the road profile, friction and bank angle under each wheel by distance travelled">
  <TypeDefinitions>
    <SimpleType name="SteeringMode" description="Where the Driver's steering-wheel angle comes from">
      <Enumeration>
        <Item name="open_loop" value="0" description="The scenario table's steering_wheel_angle"/>
        <Item name="path_follower" value="1" description="Follow path_file (with the path_controller)"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="PathController" description="How the Driver's path follower steers">
      <Enumeration>
        <Item name="pure_pursuit" value="0" description="Pure pursuit towards the path point preview_distance + preview_time * vx ahead"/>
        <Item name="preview" value="1" description="Preview: at the car's pose predicted prediction_time ahead, the path's curvature (kinematic plus understeer_gradient) and a correction that cancels the lateral error predicted preview_distance + preview_time * vx further on from the lateral and heading errors (direction of travel against the path heading)"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.001"/>
  <ModelVariables>
    <!-- inputs: from the vehicle -->
    <ScalarVariable name="vx" causality="input" description="Longitudinal speed of the car (integrated to the distance travelled; fed back to the speed controller)"><Real unit="m/s" start="0"/></ScalarVariable>
    <ScalarVariable name="x" causality="input" description="Position of the car in the ground frame, x (path follower)"><Real unit="m" start="0"/></ScalarVariable>
    <ScalarVariable name="y" causality="input" description="Position of the car in the ground frame, y (path follower)"><Real unit="m" start="0"/></ScalarVariable>
    <ScalarVariable name="yaw" causality="input" description="Heading of the car, from the ground x axis, positive to the left (path follower)"><Real unit="rad" start="0"/></ScalarVariable>
    <!-- outputs: to the vehicle -->
    <ScalarVariable name="steering_wheel_angle" causality="output" description="Steering-wheel angle, positive to the left"><Real unit="rad"/></ScalarVariable>
    <ScalarVariable name="drive_torque" causality="output" description="Drive torque demand on the front axle, total, from the speed controller (0 while coasting)"><Real unit="N.m"/></ScalarVariable>
    <ScalarVariable name="brake_demand" causality="output" description="Total driver brake torque: the scenario's brake_demand plus the speed controller's braking"><Real unit="N.m"/></ScalarVariable>
    <ScalarVariable name="road_height_fl" causality="output" description="Road height under the front left wheel (left track at the distance travelled)"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="road_height_fr" causality="output" description="Road height under the front right wheel (right track at the distance travelled)"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="road_height_rl" causality="output" description="Road height under the rear left wheel (left track one wheelbase behind)"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="road_height_rr" causality="output" description="Road height under the rear right wheel (right track one wheelbase behind)"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="friction_fl" causality="output" description="Tyre-road friction coefficient under the front left wheel"><Real unit="1"/></ScalarVariable>
    <ScalarVariable name="friction_fr" causality="output" description="Tyre-road friction coefficient under the front right wheel"><Real unit="1"/></ScalarVariable>
    <ScalarVariable name="friction_rl" causality="output" description="Tyre-road friction coefficient under the rear left wheel"><Real unit="1"/></ScalarVariable>
    <ScalarVariable name="friction_rr" causality="output" description="Tyre-road friction coefficient under the rear right wheel"><Real unit="1"/></ScalarVariable>
    <ScalarVariable name="road_bank_angle" causality="output" description="Road bank (cross-slope) angle under the car, positive when the road's left edge is higher: the mean of the road table's bank_angle at the front and the rear axle (0 without a road table or without that column)"><Real unit="rad" displayUnit="deg"/></ScalarVariable>
    <!-- outputs: for logging and metrics -->
    <ScalarVariable name="distance" causality="output" description="Distance travelled by the front axle (initial_distance plus the integral of vx)"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="vx_target" causality="output" description="Speed target of the scenario at this time"><Real unit="m/s"/></ScalarVariable>
    <ScalarVariable name="path_lateral_error" causality="output" description="Lateral distance of the car from the reference path, positive when the car is left of it (0 in open-loop steering)"><Real unit="m"/></ScalarVariable>
    <!-- parameters: tables -->
    <ScalarVariable name="scenario_file" causality="parameter" variability="fixed" description="scenario.csv (time [s], steering_wheel_angle [rad], vx_target [m/s], speed_control [1 hold vx_target, 0 coast; the controller is on while the interpolated value is >= 0.5], brake_demand [N.m]), linear interpolation, held after the last row: absolute path, or relative to the FMU's resources folder; empty: scenario.csv in the resources folder if there, else straight ahead, coasting, no braking"><String start=""/></ScalarVariable>
    <ScalarVariable name="path_file" causality="parameter" variability="fixed" description="path.csv (x,y) reference path for steering_mode 1: absolute path, or relative to the FMU's resources folder; empty: path.csv in the resources folder if there"><String start=""/></ScalarVariable>
    <ScalarVariable name="road_file" causality="parameter" variability="fixed" description="road.csv (distance [m], height_left, height_right [m], friction_left, friction_right [-], and optionally bank_angle [rad, left edge higher positive, within +-0.5; 0 when the column is missing]): absolute path, or relative to the FMU's resources folder; empty: road.csv in the resources folder if there, else a flat road, friction 1"><String start=""/></ScalarVariable>
    <!-- parameters: steering -->
    <ScalarVariable name="steering_mode" causality="parameter" variability="fixed" description="Open loop (steering_wheel_angle from the scenario table) or path follower on path_file (path_controller: pure pursuit or preview); see SteeringMode"><Enumeration declaredType="SteeringMode" start="0"/></ScalarVariable>
    <ScalarVariable name="preview_distance" causality="parameter" variability="fixed" description="Path follower: look-ahead distance at standstill (the look-ahead is preview_distance + preview_time * vx)"><Real min="0" minExclusive="true" unit="m" start="1.25"/></ScalarVariable>
    <ScalarVariable name="preview_time" causality="parameter" variability="fixed" description="Path follower: look-ahead time (look-ahead distance grows with speed)"><Real min="0" unit="s" start="0.1"/></ScalarVariable>
    <ScalarVariable name="steering_ratio" causality="parameter" variability="fixed" description="Steering-wheel angle over road-wheel angle (path follower)"><Real min="0" minExclusive="true" unit="1" start="15"/></ScalarVariable>
    <ScalarVariable name="wheelbase" causality="parameter" variability="fixed" description="Wheelbase: the rear wheels see the road this far behind the front ones; pure-pursuit geometry"><Real min="0" minExclusive="true" unit="m" start="2.6"/></ScalarVariable>
    <ScalarVariable name="max_steering_wheel_angle" causality="parameter" variability="fixed" description="Path follower: limit of the steering-wheel angle"><Real min="0" minExclusive="true" unit="rad" start="9.42477796076938" displayUnit="deg"/></ScalarVariable>
    <ScalarVariable name="max_steering_wheel_rate" causality="parameter" variability="fixed" description="Path follower: limit of the steering-wheel rate"><Real min="0" minExclusive="true" unit="rad/s" start="17.453292519943297" displayUnit="deg/s"/></ScalarVariable>
    <!-- parameters: speed controller -->
    <ScalarVariable name="speed_kp" causality="parameter" variability="fixed" description="Speed controller: proportional gain, drive torque per speed error [N.m/(m/s)]"><Real min="0" unit="N.s" start="800"/></ScalarVariable>
    <ScalarVariable name="speed_ki" causality="parameter" variability="fixed" description="Speed controller: integral gain, drive torque per integrated speed error [N.m/m]"><Real min="0" unit="N" start="150"/></ScalarVariable>
    <ScalarVariable name="drive_torque_max" causality="parameter" variability="fixed" description="Speed controller: largest drive torque (front axle total)"><Real min="0" unit="N.m" start="2000"/></ScalarVariable>
    <ScalarVariable name="speed_control_brakes" causality="parameter" variability="fixed" description="Speed controller: true, a negative torque demand becomes brake torque added to the scenario's brake_demand (up to speed_brake_max); false, the demand is clipped at zero drive torque and the scenario alone brakes"><Boolean start="true"/></ScalarVariable>
    <ScalarVariable name="speed_brake_max" causality="parameter" variability="fixed" description="Speed controller: largest brake torque it may demand (total)"><Real min="0" unit="N.m" start="3000"/></ScalarVariable>
    <ScalarVariable name="road_by_time" causality="parameter" variability="fixed" description="4-post rig: true, the road table's distance column is read as time [s] (the actuators play the table whatever the car's speed), the front wheels at time t and the rear wheels at t - rig_rear_delay; false, the table is read by distance travelled"><Boolean start="false"/></ScalarVariable>
    <ScalarVariable name="rig_rear_delay" causality="parameter" variability="fixed" description="4-post rig (road_by_time): how much later the rear actuators play the table than the front ones"><Real min="0" unit="s" start="0"/></ScalarVariable>
    <ScalarVariable name="initial_distance" causality="parameter" variability="fixed" description="Distance travelled at the start time (where the front wheels stand on the road table)"><Real unit="m" start="0"/></ScalarVariable>
    <!-- parameters: path follower, preview controller -->
    <ScalarVariable name="path_controller" causality="parameter" variability="fixed" description="Path follower (steering_mode path_follower): pure pursuit or preview (see PathController)"><Enumeration declaredType="PathController" start="1"/></ScalarVariable>
    <ScalarVariable name="prediction_time" causality="parameter" variability="fixed" description="Path follower, preview: the controller acts on the car's pose predicted this long ahead along its present arc (the car's steering-to-path lag)"><Real min="0" unit="s" start="0.11"/></ScalarVariable>
    <ScalarVariable name="understeer_gradient" causality="parameter" variability="fixed" description="Path follower, preview: road-wheel angle added per lateral acceleration of the feedforward (the car's understeer gradient)"><Real unit="rad.s2/m" start="0.0055"/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>
