<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="Crasher"
  guid="{31ddb2aa-f450-4d82-a17f-1f13f79a594a}"
  description="Failure-injection fixture: first-order lag T*der(y) = u - y that fails on purpose at the first step ending after crash_time (mode 0 segfault, 1 hang, 2 fmi2Discard, 3 fmi2Error, 4 fmi2Fatal, 5 NaN output)"
  author="biouuv"
  version="1.0.0"
  license="MIT"
  generationTool="hand-written C (biouuv tools/c_fmus)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">

  <CoSimulation
    modelIdentifier="Crasher"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="false"/>

  <UnitDefinitions>
    <Unit name="1"><BaseUnit/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>

  <LogCategories>
    <Category name="logEvents" description="Mode changes: instantiation, initialization, reset, termination"/>
    <Category name="logStatusWarning" description="The injected NaN output (mode 5)"/>
    <Category name="logStatusDiscard" description="The injected fmi2Discard (mode 2)"/>
    <Category name="logStatusError" description="The injected fmi2Error (mode 3) and illegal calls"/>
    <Category name="logStatusFatal" description="The injected segfault, hang and fmi2Fatal (modes 0, 1, 4)"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.01"/>

  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="u" valueReference="0" description="Input signal"
                    causality="input" variability="continuous">
      <Real unit="1" start="0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="y" valueReference="1" description="Lagged input (NaN after the failure in mode 5)"
                    causality="output" variability="continuous" initial="exact">
      <Real unit="1" start="0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="T" valueReference="2" description="Lag time constant (must be &gt; 0)"
                    causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" start="0.02" min="1e-9"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="crash_time" valueReference="3"
                    description="The first doStep whose end time exceeds crash_time fails"
                    causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" start="1.0"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="mode" valueReference="4"
                    description="Failure: 0 segfault, 1 hang, 2 fmi2Discard, 3 fmi2Error, 4 fmi2Fatal, 5 NaN output"
                    causality="parameter" variability="fixed" initial="exact">
      <Integer start="3" min="0" max="5"/>
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <!-- y is a state: no direct feedthrough from u -->
      <Unknown index="2" dependencies=""/>
    </Outputs>
  </ModelStructure>

</fmiModelDescription>
