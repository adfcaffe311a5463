<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="FaultInjector"
  description="Sensor fault injection on one signal: insert it on any connection to fake a failing sensor"
  author="vsensor" version="0.1.0">
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.005"/>
  <ModelVariables>
    <ScalarVariable name="signal_in" causality="input" description="Healthy signal"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="signal_out" causality="output" description="Signal with the fault applied while it is active"><Real/></ScalarVariable>
    <ScalarVariable name="fault_active" causality="output" description="True while the fault is applied"><Boolean/></ScalarVariable>
    <ScalarVariable name="fault_type" causality="parameter" variability="fixed"
      description="0 none, 1 stuck at magnitude, 2 stuck at the last healthy value, 3 offset by magnitude, 4 drift at magnitude per second, 5 gain magnitude, 6 white noise of standard deviation magnitude, 7 dropout to zero, 8 delay by magnitude seconds, 9 NaN"><Integer start="0"/></ScalarVariable>
    <ScalarVariable name="start_time" causality="parameter" variability="fixed" description="Time the fault appears"><Real unit="s" start="0"/></ScalarVariable>
    <ScalarVariable name="duration" causality="parameter" variability="fixed" description="How long the fault lasts; 0 or less: to the end of the run"><Real unit="s" start="0"/></ScalarVariable>
    <ScalarVariable name="magnitude" causality="parameter" variability="fixed" description="Stuck value, offset, drift rate (per second), gain, noise standard deviation, or delay in seconds, by fault_type (in the signal's unit)"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="seed" causality="parameter" variability="fixed" description="Seed of the noise fault"><Integer start="1"/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>
