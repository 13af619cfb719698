<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Counter" guid="{8a6c2f4e-1b7d-4c2e-9f3a-5d6e7f809102}"
  description="Integer, Boolean and Enumeration outputs and inputs (C FMU for the SSP tests)" generationTool="hand-written C"
  variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="counter" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Mode"><Enumeration><Item name="Off" value="1"/><Item name="Low" value="2"/><Item name="High" value="3"/></Enumeration></SimpleType>
  </TypeDefinitions>
  <DefaultExperiment stepSize="0.05"/>
  <ModelVariables>
    <ScalarVariable name="period" valueReference="0" causality="parameter" variability="fixed" description="counting period"><Real start="0.1" unit="s"/></ScalarVariable>
    <ScalarVariable name="count" valueReference="1" causality="output" variability="discrete" initial="calculated"><Integer/></ScalarVariable>
    <ScalarVariable name="odd" valueReference="2" causality="output" variability="discrete" initial="calculated"><Boolean/></ScalarVariable>
    <ScalarVariable name="mode" valueReference="3" causality="output" variability="discrete" initial="calculated"><Enumeration declaredType="Mode"/></ScalarVariable>
    <ScalarVariable name="count_in" valueReference="4" causality="input" variability="discrete"><Integer start="0"/></ScalarVariable>
    <ScalarVariable name="odd_in" valueReference="5" causality="input" variability="discrete"><Boolean start="false"/></ScalarVariable>
    <ScalarVariable name="mode_in" valueReference="6" causality="input" variability="discrete"><Enumeration declaredType="Mode" start="1"/></ScalarVariable>
    <ScalarVariable name="count_seen" valueReference="7" causality="output" variability="discrete" initial="calculated"><Integer/></ScalarVariable>
    <ScalarVariable name="odd_seen" valueReference="8" causality="output" variability="discrete" initial="calculated"><Boolean/></ScalarVariable>
    <ScalarVariable name="mode_seen" valueReference="9" causality="output" variability="discrete" initial="calculated"><Enumeration declaredType="Mode"/></ScalarVariable>
    <ScalarVariable name="level" valueReference="10" causality="output" variability="discrete" initial="calculated"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/><Unknown index="3" dependencies=""/><Unknown index="4" dependencies=""/>
      <Unknown index="8" dependencies=""/><Unknown index="9" dependencies=""/><Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2"/><Unknown index="3"/><Unknown index="4"/><Unknown index="8"/><Unknown index="9"/>
      <Unknown index="10"/><Unknown index="11"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
