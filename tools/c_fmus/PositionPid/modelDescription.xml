<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="PositionPid"
  guid="{7d3f6c2e-5b1a-4e8f-9c0d-2a6b8e4f1d37}"
  description="Third-party-style position PID in millimetres: force = clip(Kp*e + I + Kd*D), e = reference - measurement, filtered derivative on the measurement, conditional-integration anti-windup; no FMU state support"
  author="biouuv"
  version="1.0.0"
  license="MIT"
  generationTool="hand-written C (biouuv tools/c_fmus)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">

  <CoSimulation
    modelIdentifier="PositionPid"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"
    providesDirectionalDerivative="false"/>

  <UnitDefinitions>
    <Unit name="mm"><BaseUnit m="1" factor="0.001"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="N/mm"><BaseUnit kg="1" s="-2" factor="1000"/></Unit>
    <Unit name="N/mm.s"><BaseUnit kg="1" s="-3" factor="1000"/></Unit>
    <Unit name="N.s/mm"><BaseUnit kg="1" s="-1" factor="1000"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>

  <LogCategories>
    <Category name="logEvents" description="Mode changes: instantiation, initialization, reset, termination"/>
    <Category name="logStatusError" description="Calls that return fmi2Error (including every FMU-state call)"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.001"/>

  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="measurement" valueReference="0" description="Measured position"
                    causality="input" variability="continuous">
      <Real unit="mm" start="0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="reference" valueReference="1" description="Position reference"
                    causality="input" variability="continuous">
      <Real unit="mm" start="0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="force" valueReference="2" description="Force command (direct feedthrough of both inputs)"
                    causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="Kp" valueReference="3" description="Proportional gain"
                    causality="parameter" variability="tunable" initial="exact">
      <Real unit="N/mm" start="0.001"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="Ki" valueReference="4" description="Integral gain"
                    causality="parameter" variability="tunable" initial="exact">
      <Real unit="N/mm.s" start="0"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="Kd" valueReference="5" description="Derivative gain"
                    causality="parameter" variability="tunable" initial="exact">
      <Real unit="N.s/mm" start="0"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="Tf" valueReference="6" description="Derivative filter time constant (&gt;= 0)"
                    causality="parameter" variability="tunable" initial="exact">
      <Real unit="s" start="0.01" min="0"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="F_min" valueReference="7" description="Lower force limit"
                    causality="parameter" variability="tunable" initial="exact">
      <Real unit="N" start="-1000000"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="F_max" valueReference="8" description="Upper force limit"
                    causality="parameter" variability="tunable" initial="exact">
      <Real unit="N" start="1000000"/>
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <!-- force = Kp*(reference - measurement) + ...: direct feedthrough of both inputs -->
      <Unknown index="3" dependencies="1 2"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3" dependencies="1 2 4 6 8 9"/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>
