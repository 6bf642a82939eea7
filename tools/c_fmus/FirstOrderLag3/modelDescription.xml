<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="3.0"
  modelName="FirstOrderLag3"
  instantiationToken="{a47de6e2-2b2d-4db4-ad6a-494562b5ac13}"
  description="Servo-valve / actuator lag T*der(y) = K*u - y (FMI 3.0), solved exactly over each communication step with u held"
  author="biouuv"
  version="1.0.0"
  license="MIT"
  generationTool="hand-written C (biouuv tools/c_fmus)"
  variableNamingConvention="flat">

  <CoSimulation
    modelIdentifier="FirstOrderLag3"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUState="true"
    canSerializeFMUState="true"
    providesDirectionalDerivatives="false"
    providesAdjointDerivatives="false"
    hasEventMode="false"
    maxOutputDerivativeOrder="0"/>

  <UnitDefinitions>
    <Unit name="1"><BaseUnit/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>

  <LogCategories>
    <Category name="logEvents" description="Mode changes: instantiation, initialization, reset, termination"/>
    <Category name="logStatusError" description="Calls that return fmi3Error"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="0.2" stepSize="0.001"/>

  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" unit="s"
             description="Simulation time"/>
    <Float64 name="u" valueReference="1" causality="input" variability="continuous" unit="N" start="0"
             description="Commanded force (input, held constant over each step)"/>
    <Float64 name="y" valueReference="2" causality="output" variability="continuous" initial="calculated" unit="N"
             description="Actuator force (lagged output)"/>
    <Float64 name="T" valueReference="3" causality="parameter" variability="tunable" initial="exact" unit="s"
             start="0.02" min="1e-9" description="Time constant (must be &gt; 0)"/>
    <Float64 name="K" valueReference="4" causality="parameter" variability="tunable" initial="exact" unit="1"
             start="1" description="Static gain"/>
    <Float64 name="y0" valueReference="5" causality="parameter" variability="fixed" initial="exact" unit="N"
             start="0" description="Initial value of y"/>
  </ModelVariables>

  <ModelStructure>
    <!-- y is a state: no direct feedthrough from u; at initialization y = y0 -->
    <Output valueReference="2" dependencies=""/>
    <InitialUnknown valueReference="2" dependencies="5"/>
  </ModelStructure>

</fmiModelDescription>
