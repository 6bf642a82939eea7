<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="FirstOrderLag"
  guid="{c2675aff-2777-4f5d-9f1e-b159f346562b}"
  description="Servo-valve / actuator lag T*der(y) = K*u - y, solved exactly over each communication step with u held"
  author="biouuv"
  version="1.0.0"
  license="MIT"
  generationTool="hand-written C (biouuv tools/c_fmus)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">

  <CoSimulation
    modelIdentifier="FirstOrderLag"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="false"/>

  <UnitDefinitions>
    <Unit name="1"><BaseUnit/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>

  <LogCategories>
    <Category name="logEvents" description="Mode changes: instantiation, initialization, reset, termination"/>
    <Category name="logStatusError" description="Calls that return fmi2Error"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="0.2" stepSize="0.001"/>

  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="u" valueReference="0" description="Commanded force (input, held constant over each step)"
                    causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="y" valueReference="1" description="Actuator force (lagged output)"
                    causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="T" valueReference="2" description="Time constant (must be &gt; 0)"
                    causality="parameter" variability="tunable" initial="exact">
      <Real unit="s" start="0.02" min="1e-9"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="K" valueReference="3" description="Static gain"
                    causality="parameter" variability="tunable" initial="exact">
      <Real unit="1" start="1"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="y0" valueReference="4" description="Initial value of y"
                    causality="parameter" variability="fixed" initial="exact">
      <Real unit="N" start="0"/>
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <!-- y is a state: no direct feedthrough from u -->
      <Unknown index="2" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <!-- y(start) = y0 -->
      <Unknown index="2" dependencies="5"/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>
