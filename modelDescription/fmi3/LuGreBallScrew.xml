<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="LuGreBallScrew" instantiationToken="{4355c230-35e5-41d3-ac64-3ff823aa5237}" description="Ball-screw servo shaft with LuGre dynamic friction (eqs. 1-5 of the paper)" generationTool="frictionfmu 0.1.0" variableNamingConvention="flat">
  <ModelExchange modelIdentifier="LuGreBallScrew" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" providesAdjointDerivatives="false" providesPerElementDependencies="true" needsCompletedIntegratorStep="false" providesEvaluateDiscreteStates="false"/>
  <CoSimulation modelIdentifier="LuGreBallScrew" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="true" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="true" providesEvaluateDiscreteStates="false"/>
  <UnitDefinitions>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
    </Unit>
    <Unit name="rad/s2">
      <BaseUnit s="-2" rad="1"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N.m/rad">
      <BaseUnit kg="1" m="2" s="-2" rad="-1"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="Errors: misuse of the FMI API, invalid values, failed steps"/>
    <Category name="logStatusWarning" description="Warnings: accepted calls that deserve attention"/>
    <Category name="logEvents" description="Lifecycle events: instantiate, initialise, terminate, reset"/>
    <Category name="logAll" description="Everything, including per-call debug messages"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="20" stepSize="0.004"/>
  <ModelVariables>
    <Float64 name="time" valueReference="22" causality="independent" variability="continuous" description="Simulation time" unit="s"/>
    <Float64 name="u" valueReference="0" causality="input" variability="continuous" description="Motor torque on the screw shaft" unit="N.m" start="0.0"/>
    <Float64 name="T_load" valueReference="1" causality="input" variability="continuous" description="External torque, adds to u" unit="N.m" start="0.0"/>
    <Float64 name="q" valueReference="2" causality="output" variability="continuous" initial="calculated" description="Shaft position" unit="rad"/>
    <Float64 name="qdot" valueReference="3" causality="output" variability="continuous" initial="calculated" description="Shaft velocity; also der(q), the first state derivative of Model Exchange" unit="rad/s" derivative="2"/>
    <Float64 name="z" valueReference="4" causality="output" variability="continuous" initial="calculated" description="LuGre bristle deflection, the hidden friction state (eq. 2)" unit="rad"/>
    <Float64 name="T_f" valueReference="5" causality="output" variability="continuous" initial="calculated" description="LuGre friction torque sigma0*z + sigma1*zdot (eq. 5; viscous part excluded)" unit="N.m"/>
    <Float64 name="q_meas" valueReference="6" causality="output" variability="continuous" initial="calculated" description="Encoder reading: q quantised to 2*pi/encoder_counts; equals q when encoder_counts = 0" unit="rad"/>
    <Float64 name="J" valueReference="7" causality="parameter" variability="fixed" initial="exact" description="Inertia of the shaft (&gt; 0)" unit="kg.m2" start="0.246"/>
    <Float64 name="sigma0" valueReference="8" causality="parameter" variability="tunable" initial="exact" description="Bristle stiffness (&gt; 0)" unit="N.m/rad" start="86.4"/>
    <Float64 name="sigma1" valueReference="9" causality="parameter" variability="tunable" initial="exact" description="Bristle damping (&gt;= 0)" unit="N.m.s/rad" start="4.7"/>
    <Float64 name="sigma2" valueReference="10" causality="parameter" variability="tunable" initial="exact" description="Viscous friction (&gt;= 0; not in the paper&apos;s Table 1)" unit="N.m.s/rad" start="0.05"/>
    <Float64 name="T_c" valueReference="11" causality="parameter" variability="tunable" initial="exact" description="Coulomb friction (0 &lt; T_c &lt;= T_s)" unit="N.m" start="0.088"/>
    <Float64 name="T_s" valueReference="12" causality="parameter" variability="tunable" initial="exact" description="Stiction level (&gt;= T_c)" unit="N.m" start="0.11"/>
    <Float64 name="qdot_s" valueReference="13" causality="parameter" variability="tunable" initial="exact" description="Stribeck velocity (&gt; 0)" unit="rad/s" start="0.056"/>
    <Float64 name="stribeck_exponent" valueReference="14" causality="parameter" variability="tunable" initial="exact" description="Exponent i of eq. 4 (&gt; 0)" unit="1" start="2.0"/>
    <Float64 name="q0" valueReference="15" causality="parameter" variability="fixed" initial="exact" description="Initial position" unit="rad" start="0.0"/>
    <Float64 name="qdot0" valueReference="16" causality="parameter" variability="fixed" initial="exact" description="Initial velocity" unit="rad/s" start="0.0"/>
    <Float64 name="z0" valueReference="17" causality="parameter" variability="fixed" initial="exact" description="Initial bristle deflection" unit="rad" start="0.0"/>
    <Int32 name="encoder_counts" valueReference="18" causality="parameter" variability="fixed" initial="exact" description="Encoder counts per revolution, 0 = ideal sensor (&gt;= 0)" start="0"/>
    <Float64 name="integrator_tolerance" valueReference="19" causality="parameter" variability="fixed" initial="exact" description="Local error tolerance of the adaptive integrator (Dormand-Prince 5(4), switching to the L-stable Rosenbrock ROS4 where the bristles are stiff), relative to the state scale (0 &lt; tol &lt;= 1e-3); not in the contract v1" unit="1" start="1e-10"/>
    <Float64 name="qddot" valueReference="20" causality="local" variability="continuous" initial="calculated" description="Shaft acceleration der(qdot) (eq. 1), a state derivative of Model Exchange" unit="rad/s2" derivative="3"/>
    <Float64 name="zdot" valueReference="21" causality="local" variability="continuous" initial="calculated" description="Bristle deflection rate der(z) (eq. 2), a state derivative of Model Exchange" unit="rad/s" derivative="4"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies="2"/>
    <Output valueReference="3" dependencies="3"/>
    <Output valueReference="4" dependencies="4"/>
    <Output valueReference="5" dependencies="3 4"/>
    <Output valueReference="6" dependencies="2"/>
    <ContinuousStateDerivative valueReference="3" dependencies="3"/>
    <ContinuousStateDerivative valueReference="20" dependencies="0 1 3 4"/>
    <ContinuousStateDerivative valueReference="21" dependencies="3 4"/>
    <InitialUnknown valueReference="2" dependencies="15"/>
    <InitialUnknown valueReference="3" dependencies="16"/>
    <InitialUnknown valueReference="4" dependencies="17"/>
    <InitialUnknown valueReference="5" dependencies="8 9 11 12 13 14 16 17"/>
    <InitialUnknown valueReference="6" dependencies="15 18"/>
    <InitialUnknown valueReference="20" dependencies="0 1 7 8 9 10 11 12 13 14 16 17"/>
    <InitialUnknown valueReference="21" dependencies="11 12 13 14 16 17"/>
  </ModelStructure>
</fmiModelDescription>
