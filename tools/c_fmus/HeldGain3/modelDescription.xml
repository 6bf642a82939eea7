<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="3.0"
  modelName="HeldGain3"
  instantiationToken="{6f1c2b9e-3d54-4a8e-9b27-5c0e8d41a7f3}"
  description="y = K*u whose output, in Step Mode, is held from the last step (FMI 3.0); recomputed in Initialization and Event Mode"
  author="biouuv"
  version="1.0.0"
  license="MIT"
  generationTool="hand-written C (biouuv tools/c_fmus)"
  variableNamingConvention="flat">

  <CoSimulation
    modelIdentifier="HeldGain3"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUState="true"
    canSerializeFMUState="true"
    providesDirectionalDerivatives="false"
    providesAdjointDerivatives="false"
    hasEventMode="true"
    maxOutputDerivativeOrder="0"/>

  <LogCategories>
    <Category name="logEvents" description="Mode changes: instantiation, initialization, reset, termination"/>
    <Category name="logStatusError" description="Calls that return fmi3Error"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>

  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"
             description="Simulation time"/>
    <Float64 name="u" valueReference="1" causality="input" variability="continuous" start="0"
             description="Input"/>
    <Float64 name="y" valueReference="2" causality="output" variability="continuous" initial="calculated"
             description="K*u: held from the last step in Step Mode, recomputed in Initialization and Event Mode"/>
    <Float64 name="K" valueReference="3" causality="parameter" variability="tunable" initial="exact" start="1"
             description="Gain"/>
  </ModelVariables>

  <ModelStructure>
    <Output valueReference="2" dependencies="1 3"/>
    <InitialUnknown valueReference="2" dependencies="1 3"/>
  </ModelStructure>

</fmiModelDescription>
