<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Decay3" instantiationToken="{b6f1e0c2-22b1-4c57-9d1e-0b5a11e2b303}"
  description="n first-order decays with array variables, FMI 3.0 co-simulation and Model Exchange (C FMU for the master's tests)"
  generationTool="hand-written C" variableNamingConvention="structured">
  <ModelExchange modelIdentifier="decay3" canGetAndSetFMUState="true" canSerializeFMUState="true"/>
  <CoSimulation modelIdentifier="decay3" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true"
    canSerializeFMUState="true"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="1/s"><BaseUnit s="-1"/></Unit>
    <Unit name="1"/>
  </UnitDefinitions>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" unit="s"/>
    <UInt64 name="n" valueReference="1" causality="structuralParameter" variability="fixed" start="3"/>
    <Float64 name="k" valueReference="2" causality="parameter" variability="fixed" start="1 2 3" unit="1/s">
      <Dimension valueReference="1"/>
    </Float64>
    <Float64 name="x0" unit="1" valueReference="3" causality="parameter" variability="fixed" start="1 1 1">
      <Dimension valueReference="1"/>
    </Float64>
    <Float64 name="x" unit="1" valueReference="4" causality="output" variability="continuous" initial="calculated">
      <Dimension valueReference="1"/>
    </Float64>
    <Float64 name="der(x)" unit="1/s" valueReference="5" causality="local" variability="continuous" initial="calculated" derivative="4">
      <Dimension valueReference="1"/>
    </Float64>
    <Float64 name="u" unit="1" valueReference="6" causality="input" variability="continuous" start="0 0 0">
      <Dimension valueReference="1"/>
    </Float64>
    <Float64 name="y" unit="1" valueReference="7" causality="output" variability="continuous" initial="calculated" description="x + u">
      <Dimension valueReference="1"/>
    </Float64>
    <Float64 name="m" unit="1" valueReference="8" causality="output" variability="continuous" initial="calculated" description="m[i,j] = i x[j]">
      <Dimension start="2"/>
      <Dimension valueReference="1"/>
    </Float64>
    <Int32 name="ids" valueReference="9" causality="parameter" variability="fixed" start="7 8">
      <Dimension start="2"/>
    </Int32>
    <Int32 name="twice" valueReference="10" causality="output" variability="discrete" initial="calculated">
      <Dimension start="2"/>
    </Int32>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="4" dependencies=""/>
    <Output valueReference="7" dependencies="6"/>
    <Output valueReference="8" dependencies=""/>
    <Output valueReference="10" dependencies=""/>
    <ContinuousStateDerivative valueReference="5"/>
    <InitialUnknown valueReference="4"/>
    <InitialUnknown valueReference="5"/>
    <InitialUnknown valueReference="7"/>
    <InitialUnknown valueReference="8"/>
    <InitialUnknown valueReference="10"/>
  </ModelStructure>
</fmiModelDescription>
