<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="FaultInjector"
  description="Sensor fault injection on one signal: insert it on any connection to fake a failing sensor">
  <TypeDefinitions>
    <SimpleType name="FaultType" description="What the FaultInjector does to signal_in while the fault is active">
      <Enumeration>
        <Item name="none" value="0" description="No fault: signal_out = signal_in"/>
        <Item name="stuck_value" value="1" description="Stuck at magnitude"/>
        <Item name="stuck_last" value="2" description="Stuck at the last healthy value"/>
        <Item name="offset" value="3" description="Offset by magnitude"/>
        <Item name="drift" value="4" description="Drift at magnitude per second from start_time"/>
        <Item name="gain" value="5" description="Multiplied by magnitude"/>
        <Item name="noise" value="6" description="White noise of standard deviation magnitude added"/>
        <Item name="dropout" value="7" description="Dropout to zero, signal_valid false"/>
        <Item name="delay" value="8" description="Delayed by magnitude seconds"/>
        <Item name="nan" value="9" description="The sensor delivers NaN: signal_out holds the substitute (see Substitute), signal_valid false"/>
        <Item name="invalid" value="10" description="The sensor flags its value invalid: signal_out holds the substitute (see Substitute), signal_valid false"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="Substitute" description="What signal_out carries while a nan or invalid fault is active">
      <Enumeration>
        <Item name="last_valid" value="0" description="The last valid value (held, as a bus gateway does)"/>
        <Item name="value" value="1" description="substitute_value, a defined substitute"/>
        <Item name="nan" value="2" description="NaN itself, a raw signal with no bus (the nan fault only; to test a consumer's refusal of non-finite inputs)"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.005"/>
  <ModelVariables>
    <ScalarVariable name="signal_in" causality="input" description="Healthy signal"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="signal_out" causality="output" description="Signal with the fault applied while it is active"><Real/></ScalarVariable>
    <ScalarVariable name="fault_active" causality="output" description="True while the fault is applied"><Boolean/></ScalarVariable>
    <ScalarVariable name="signal_valid" causality="output" description="Signal qualifier: false while a dropout, nan or invalid fault is active (wire it to the consumer's *_valid input)"><Boolean/></ScalarVariable>
    <ScalarVariable name="fault_type" causality="parameter" variability="fixed"
      description="The fault applied (see FaultType)"><Enumeration declaredType="FaultType" start="0"/></ScalarVariable>
    <ScalarVariable name="start_time" causality="parameter" variability="fixed" description="Time the fault appears"><Real unit="s" start="0"/></ScalarVariable>
    <ScalarVariable name="duration" causality="parameter" variability="fixed" description="How long the fault lasts; 0 or less: to the end of the run"><Real unit="s" start="0"/></ScalarVariable>
    <ScalarVariable name="magnitude" causality="parameter" variability="fixed" description="Stuck value, offset, drift rate (per second), gain, noise standard deviation, or delay in seconds, by fault_type (in the signal's unit)"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="substitute" causality="parameter" variability="fixed" description="What signal_out carries during a nan or invalid fault (see Substitute)"><Enumeration declaredType="Substitute" start="0"/></ScalarVariable>
    <ScalarVariable name="substitute_value" causality="parameter" variability="fixed" description="The defined substitute value of substitute = value"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="seed" causality="parameter" variability="fixed" description="Seed of the noise fault"><Integer start="1"/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>
