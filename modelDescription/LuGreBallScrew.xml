<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="LuGreBallScrew" guid="{f1521a28-be4e-381f-ce9f-7fa691095ec6}" description="Ball-screw servo shaft with LuGre dynamic friction (eqs. 1-5 of the paper)" generationTool="frictionfmu 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="LuGreBallScrew" needsExecutionTool="false" completedIntegratorStepNotNeeded="true" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true"/>
  <CoSimulation modelIdentifier="LuGreBallScrew" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="1">
      <BaseUnit/>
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
  <VendorAnnotations>
    <Tool name="frictionfmu">
      <StudyCase name="case2" factor="2" parameters="T_c T_s sigma0 sigma1 sigma2"/>
    </Tool>
  </VendorAnnotations>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous" description="Motor torque on the screw shaft">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="T_load" valueReference="1" causality="input" variability="continuous" description="External torque, adds to u">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="q" valueReference="2" causality="output" variability="continuous" initial="calculated" description="Shaft position">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="qdot" valueReference="3" causality="output" variability="continuous" initial="calculated" description="Shaft velocity; also der(q), the first state derivative of Model Exchange">
      <Real unit="rad/s" derivative="3"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="z" valueReference="4" causality="output" variability="continuous" initial="calculated" description="LuGre bristle deflection, the hidden friction state (eq. 2)">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="T_f" valueReference="5" causality="output" variability="continuous" initial="calculated" description="LuGre friction torque sigma0*z + sigma1*zdot (eq. 5; viscous part excluded)">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="q_meas" valueReference="6" causality="output" variability="continuous" initial="calculated" description="Encoder reading: q quantised to 2*pi/encoder_counts; equals q when encoder_counts = 0">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="J" valueReference="7" causality="parameter" variability="fixed" initial="exact" description="Inertia of the shaft (&gt; 0)">
      <Real unit="kg.m2" start="0.246"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="sigma0" valueReference="8" causality="parameter" variability="tunable" initial="exact" description="Bristle stiffness (&gt; 0)">
      <Real unit="N.m/rad" start="86.4"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="sigma1" valueReference="9" causality="parameter" variability="tunable" initial="exact" description="Bristle damping (&gt;= 0)">
      <Real unit="N.m.s/rad" start="4.7"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="sigma2" valueReference="10" causality="parameter" variability="tunable" initial="exact" description="Viscous friction (&gt;= 0; not in the paper&apos;s Table 1)">
      <Real unit="N.m.s/rad" start="0.05"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="T_c" valueReference="11" causality="parameter" variability="tunable" initial="exact" description="Coulomb friction (0 &lt; T_c &lt;= T_s)">
      <Real unit="N.m" start="0.088"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="T_s" valueReference="12" causality="parameter" variability="tunable" initial="exact" description="Stiction level (&gt;= T_c)">
      <Real unit="N.m" start="0.11"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="qdot_s" valueReference="13" causality="parameter" variability="tunable" initial="exact" description="Stribeck velocity (&gt; 0)">
      <Real unit="rad/s" start="0.056"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="stribeck_exponent" valueReference="14" causality="parameter" variability="tunable" initial="exact" description="Exponent i of eq. 4 (&gt; 0)">
      <Real unit="1" start="2.0"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="q0" valueReference="15" causality="parameter" variability="fixed" initial="exact" description="Initial position">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="qdot0" valueReference="16" causality="parameter" variability="fixed" initial="exact" description="Initial velocity">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="z0" valueReference="17" causality="parameter" variability="fixed" initial="exact" description="Initial bristle deflection">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="encoder_counts" valueReference="18" causality="parameter" variability="fixed" initial="exact" description="Encoder counts per revolution, 0 = ideal sensor (&gt;= 0)">
      <Integer start="0"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="integrator_tolerance" valueReference="19" causality="parameter" variability="fixed" initial="exact" description="Local error tolerance of the adaptive integrator (Dormand-Prince 5(4), switching to the L-stable Rosenbrock ROS4 where the bristles are stiff), relative to the state scale (0 &lt; tol &lt;= 1e-3); not in the contract v1">
      <Real unit="1" start="1e-10"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="qddot" valueReference="20" causality="local" variability="continuous" initial="calculated" description="Shaft acceleration der(qdot) (eq. 1), a state derivative of Model Exchange">
      <Real unit="rad/s2" derivative="4"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="zdot" valueReference="21" causality="local" variability="continuous" initial="calculated" description="Bristle deflection rate der(z) (eq. 2), a state derivative of Model Exchange">
      <Real unit="rad/s" derivative="5"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies="3"/>
      <Unknown index="4" dependencies="4"/>
      <Unknown index="5" dependencies="5"/>
      <Unknown index="6" dependencies="4 5"/>
      <Unknown index="7" dependencies="3"/>
    </Outputs>
    <Derivatives>
      <Unknown index="4" dependencies="4"/>
      <Unknown index="21" dependencies="1 2 4 5"/>
      <Unknown index="22" dependencies="4 5"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="3" dependencies="16"/>
      <Unknown index="4" dependencies="17"/>
      <Unknown index="5" dependencies="18"/>
      <Unknown index="6" dependencies="9 10 12 13 14 15 17 18"/>
      <Unknown index="7" dependencies="16 19"/>
      <Unknown index="21" dependencies="1 2 8 9 10 11 12 13 14 15 17 18"/>
      <Unknown index="22" dependencies="12 13 14 15 17 18"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
