<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Lag" guid="{5d0c5f7e-6a7e-4a55-9a59-6b1b1d8b7c01}"
  description="First-order lag T y' = u - y (C FMU for the master's tests)" generationTool="hand-written C"
  variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="lag" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
  </UnitDefinitions>
  <ModelVariables>
    <ScalarVariable name="T" valueReference="0" causality="parameter" variability="fixed" description="time constant"><Real start="0.1" unit="s"/></ScalarVariable>
    <ScalarVariable name="y0" valueReference="1" causality="parameter" variability="fixed" description="initial output"><Real start="0" unit="N"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="2" causality="input" variability="continuous" description="input (a displacement, read as a force demand by gain 1 N/m)"><Real start="0" unit="m"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="3" causality="output" variability="continuous" initial="calculated" description="output"><Real unit="N"/></ScalarVariable>
    <ScalarVariable name="end_at" valueReference="4" causality="parameter" variability="fixed" description="a step from this time on ends the simulation: Discard + fmi2Terminated (test aid; &lt;0 never)"><Real start="-1" unit="s"/></ScalarVariable>
    <ScalarVariable name="discard_at" valueReference="5" causality="parameter" variability="fixed" description="a step from this time on returns Discard, not terminated (test aid; &lt;0 never)"><Real start="-1" unit="s"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="4" dependencies=""/></Outputs>
    <InitialUnknowns><Unknown index="4" dependencies="2"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
