<?xml version="1.0" encoding="UTF-8"?>
<!-- The semi-active damper map (fmu_src/common/vs_damper.h), shared by the VehiclePlant (force
     from current) and the SkyhookController (current from force, the inverse of the same map).
     Included in each by <ParameterGroup ref="damper_map"/>; the build generates
     VS_GROUP_DAMPER_MAP (their value references in this order, the order of vs_damper_load) and
     vsensor.cosim.vehicle.DAMPER_MAP_PARAMETERS reads the names from here.  Relations between
     them (current_max > current_min, hard >= soft) are checked by vs_damper_setup. -->
<ParameterGroup name="damper_map">
  <ScalarVariable name="damper_current_min" causality="parameter" variability="fixed" description="Softest damper current"><Real unit="A" start="0.3" min="0"/></ScalarVariable>
  <ScalarVariable name="damper_current_max" causality="parameter" variability="fixed" description="Hardest damper current (above damper_current_min)"><Real unit="A" start="1.6" min="0" minExclusive="true"/></ScalarVariable>
  <ScalarVariable name="damper_reference_velocity" causality="parameter" variability="fixed" description="Stroke speed at which the damper forces below are given"><Real unit="m/s" start="0.5" min="0" minExclusive="true"/></ScalarVariable>
  <ScalarVariable name="damper_force_soft_rebound" causality="parameter" variability="fixed" description="Rebound force at the reference speed, softest current"><Real unit="N" start="1000.0" min="0" minExclusive="true"/></ScalarVariable>
  <ScalarVariable name="damper_force_hard_rebound" causality="parameter" variability="fixed" description="Rebound force at the reference speed, hardest current (at least the soft one)"><Real unit="N" start="4000.0" min="0" minExclusive="true"/></ScalarVariable>
  <ScalarVariable name="damper_force_soft_compression" causality="parameter" variability="fixed" description="Compression force at the reference speed, softest current"><Real unit="N" start="500.0" min="0" minExclusive="true"/></ScalarVariable>
  <ScalarVariable name="damper_force_hard_compression" causality="parameter" variability="fixed" description="Compression force at the reference speed, hardest current (at least the soft one)"><Real unit="N" start="1800.0" min="0" minExclusive="true"/></ScalarVariable>
  <ScalarVariable name="damper_knee_velocity" causality="parameter" variability="fixed" description="Knee of the digressive damper curve"><Real unit="m/s" start="0.15" min="0" minExclusive="true"/></ScalarVariable>
  <ScalarVariable name="damper_digressivity" causality="parameter" variability="fixed" description="High-speed / low-speed damper slope ratio, in (0, 1]"><Real unit="1" start="0.5" min="0" max="1" minExclusive="true"/></ScalarVariable>
</ParameterGroup>
