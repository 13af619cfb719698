<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Stairs3" instantiationToken="{b6f1e0c2-22b1-4c57-9d1e-0b5a11e2b301}"
  description="Staircase of time events, FMI 3.0 co-simulation (C FMU for the master's tests)" generationTool="hand-written C"
  variableNamingConvention="flat">
  <CoSimulation modelIdentifier="stairs3" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true"
    canSerializeFMUState="true"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <ModelVariables>
    <Float64 name="time" valueReference="8" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="x" valueReference="0" causality="output" variability="continuous" initial="exact" start="0" description="integral of y"/>
    <Float64 name="y" valueReference="1" causality="output" variability="discrete" initial="exact" start="0" description="the staircase"/>
    <Float64 name="T" valueReference="2" causality="parameter" variability="fixed" start="0.13" unit="s"/>
    <Float32 name="step" valueReference="3" causality="parameter" variability="fixed" start="1"/>
    <Int32 name="events" valueReference="4" causality="output" variability="discrete" initial="exact" start="0"/>
    <Boolean name="frozen" valueReference="5" causality="parameter" variability="fixed" start="false"/>
    <String name="label" valueReference="6" causality="parameter" variability="fixed"><Start value="stairs"/></String>
    <Float64 name="end_at" valueReference="7" causality="parameter" variability="fixed" start="-1" unit="s"/>
    <Int32 name="handled" valueReference="9" causality="output" variability="discrete" initial="exact" start="0"
      description="events handled in event mode"/>
    <Boolean name="rogue" valueReference="10" causality="parameter" variability="fixed" start="false"
      description="return early at an event even when not allowed"/>
    <Float64 name="crash_at" valueReference="11" causality="parameter" variability="fixed" start="-1" unit="s"/>
    <Int32 name="crash_in" valueReference="12" causality="parameter" variability="fixed" start="0"
      description="1 fmi3DoStep, 2 fmi3GetFloat64, 3 fmi3GetInt32: where it crashes at crash_at"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="0"/>
    <Output valueReference="1"/>
    <Output valueReference="4"/>
    <Output valueReference="9"/>
  </ModelStructure>
</fmiModelDescription>
