<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="FrictionController" guid="{ad9631c7-5908-4c90-3556-71c5247c24dd}" description="Sliding-mode friction compensation with a robust friction state observer, RFNN estimator and adaptive error estimator (SMC, SOB, SOB+RFNR)" generationTool="frictionfmu 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="FrictionController" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="1/s">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="1/s2">
      <BaseUnit s="-2"/>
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
    <Unit name="N.m/(rad.s)">
      <BaseUnit kg="1" m="2" s="-3" rad="-1"/>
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
    <!-- index 1 -->
    <ScalarVariable name="q" valueReference="0" causality="input" variability="continuous" description="Measured position">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="qdot" valueReference="1" causality="input" variability="continuous" description="Measured velocity">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="q_ref" valueReference="2" causality="input" variability="continuous" description="External reference position, used when reference = 0">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="qdot_ref" valueReference="3" causality="input" variability="continuous" description="External reference velocity, used when reference = 0">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="qddot_ref" valueReference="4" causality="input" variability="continuous" description="External reference acceleration, used when reference = 0">
      <Real unit="rad/s2" start="0.0"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="u" valueReference="5" causality="output" variability="discrete" initial="calculated" description="Torque command, saturated to +-u_max; computed at each sample instant and held in between">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="q_d" valueReference="6" causality="output" variability="discrete" initial="calculated" description="Reference position in use">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="e" valueReference="7" causality="output" variability="discrete" initial="calculated" description="Tracking error q_d - q (eq. 10)">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="s" valueReference="8" causality="output" variability="discrete" initial="calculated" description="Sliding variable edot + c1*e + c2*integral(e) (eq. 9)">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="z_hat" valueReference="9" causality="output" variability="discrete" initial="calculated" description="Observer estimate of the bristle deflection z (eqs. 37-38)">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="T_z_hat" valueReference="10" causality="output" variability="discrete" initial="calculated" description="Estimated friction torque Phi(qdot)*z_hat (eq. 20)">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="T_d_hat" valueReference="11" causality="output" variability="discrete" initial="calculated" description="RFNN estimate of the lumped friction uncertainty (eqs. 21-28)">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="U_hat" valueReference="12" causality="output" variability="discrete" initial="calculated" description="Adaptive estimate of the RFNN approximation error (eq. 41); modes 2 and 5">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="mode" valueReference="13" causality="parameter" variability="fixed" initial="exact" description="0 = SMC (eq. 11 without the friction term), 1 = SOB (eq. 20 without T_d_hat), 2 = SOB+RFNR (eq. 34), 3 = SMC + disturbance observer, 4 = PID with velocity and acceleration feedforward, 5 = SOB + friction map learned over the desired velocity">
      <Integer start="2"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="reference" valueReference="14" causality="parameter" variability="fixed" initial="exact" description="0 = external inputs q_ref, qdot_ref, qddot_ref; 1 = paper profile 0.2*(1-exp(-2*pi*0.3*t))*sin(2*pi*0.05*t)">
      <Integer start="1"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="sample_period" valueReference="15" causality="parameter" variability="fixed" initial="exact" description="Controller sampling period (&gt; 0)">
      <Real unit="s" start="0.004"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="J" valueReference="16" causality="parameter" variability="fixed" initial="exact" description="Nominal inertia used by the controller (&gt; 0)">
      <Real unit="kg.m2" start="0.246"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="sigma0" valueReference="17" causality="parameter" variability="fixed" initial="exact" description="Nominal bristle stiffness (&gt; 0)">
      <Real unit="N.m/rad" start="86.4"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="sigma1" valueReference="18" causality="parameter" variability="fixed" initial="exact" description="Nominal bristle damping (&gt; 0: the observer divides by it)">
      <Real unit="N.m.s/rad" start="4.7"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="sigma2" valueReference="19" causality="parameter" variability="fixed" initial="exact" description="Nominal viscous friction (&gt;= 0)">
      <Real unit="N.m.s/rad" start="0.05"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="T_c" valueReference="20" causality="parameter" variability="fixed" initial="exact" description="Nominal Coulomb friction (0 &lt; T_c &lt;= T_s)">
      <Real unit="N.m" start="0.088"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="T_s" valueReference="21" causality="parameter" variability="fixed" initial="exact" description="Nominal stiction level (&gt;= T_c)">
      <Real unit="N.m" start="0.11"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="qdot_s" valueReference="22" causality="parameter" variability="fixed" initial="exact" description="Nominal Stribeck velocity (&gt; 0)">
      <Real unit="rad/s" start="0.056"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="stribeck_exponent" valueReference="23" causality="parameter" variability="fixed" initial="exact" description="Nominal exponent i of eq. 4 (&gt; 0)">
      <Real unit="1" start="2.0"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="c1" valueReference="24" causality="parameter" variability="tunable" initial="exact" description="Sliding surface gain (&gt; 0)">
      <Real unit="1/s" start="2.0"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="c2" valueReference="25" causality="parameter" variability="tunable" initial="exact" description="Sliding surface integral gain (&gt;= 0)">
      <Real unit="1/s2" start="1.0"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="beta" valueReference="26" causality="parameter" variability="tunable" initial="exact" description="Reaching gain (&gt; 0; about [35, 120] works at a 4 ms sample)">
      <Real unit="N.m.s/rad" start="60.0"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="k1" valueReference="27" causality="parameter" variability="tunable" initial="exact" description="Observer gain of eq. 37 (&gt;= 0)">
      <Real unit="1" start="0.0"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="eta" valueReference="28" causality="parameter" variability="tunable" initial="exact" description="Adaptation gain of eq. 41 (&gt;= 0)">
      <Real unit="N.m/rad" start="2000.0"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="u_max" valueReference="29" causality="parameter" variability="tunable" initial="exact" description="Actuator saturation (&gt; 0)">
      <Real unit="N.m" start="3.0"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="rfnn_e_scale" valueReference="30" causality="parameter" variability="fixed" initial="exact" description="RFNN input normalisation of e (&gt; 0)">
      <Real unit="rad" start="0.001"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="rfnn_edot_scale" valueReference="31" causality="parameter" variability="fixed" initial="exact" description="RFNN input normalisation of edot (&gt; 0)">
      <Real unit="rad/s" start="0.01"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="rfnn_lr_w" valueReference="32" causality="parameter" variability="tunable" initial="exact" description="RFNN learning rate of the output weights, per second (&gt;= 0)">
      <Real unit="1" start="10000.0"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="rfnn_lr_m" valueReference="33" causality="parameter" variability="tunable" initial="exact" description="RFNN learning rate of the membership centres, per second (&gt;= 0)">
      <Real unit="1" start="1.0"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="rfnn_lr_sigma" valueReference="34" causality="parameter" variability="tunable" initial="exact" description="RFNN learning rate of the membership widths, per second (&gt;= 0)">
      <Real unit="1" start="1.0"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="rfnn_lr_r" valueReference="35" causality="parameter" variability="tunable" initial="exact" description="RFNN learning rate of the recurrent weights, per second (&gt;= 0)">
      <Real unit="1" start="1.0"/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="rfnn_seed" valueReference="36" causality="parameter" variability="fixed" initial="exact" description="Seed of the RFNN initialisation">
      <Integer start="0"/>
    </ScalarVariable>
    <!-- index 38 -->
    <ScalarVariable name="rfnn_learning_signal" valueReference="37" causality="parameter" variability="fixed" initial="exact" description="Output error delta of the RFNN learning law: 0 = e (gradient of e^2/2, eq. 29), 1 = s; not in the contract v1">
      <Integer start="0"/>
    </ScalarVariable>
    <!-- index 39 -->
    <ScalarVariable name="computation_delay" valueReference="38" causality="parameter" variability="fixed" initial="exact" description="0 = u at t_k from the inputs set at t_k (direct feedthrough); 1 = u served on [t_k, t_k+1) computed at t_k-1 from the inputs set then, at the plant state predicted one sample ahead: no direct feedthrough, the same trajectory in Gauss-Seidel and Jacobi masters">
      <Integer min="0" max="1" start="0"/>
    </ScalarVariable>
    <!-- index 40 -->
    <ScalarVariable name="dob_bandwidth" valueReference="39" causality="parameter" variability="fixed" initial="exact" description="Mode 3: bandwidth of the disturbance observer&apos;s low-pass filter (&gt; 0)">
      <Real unit="rad/s" start="200.0"/>
    </ScalarVariable>
    <!-- index 41 -->
    <ScalarVariable name="pid_kp" valueReference="40" causality="parameter" variability="fixed" initial="exact" description="Mode 4: proportional gain (&gt;= 0); default: triple pole at 87.7 rad/s on the nominal rigid body">
      <Real unit="N.m/rad" start="5682.0"/>
    </ScalarVariable>
    <!-- index 42 -->
    <ScalarVariable name="pid_ki" valueReference="41" causality="parameter" variability="fixed" initial="exact" description="Mode 4: integral gain (&gt;= 0)">
      <Real unit="N.m/(rad.s)" start="166200.0"/>
    </ScalarVariable>
    <!-- index 43 -->
    <ScalarVariable name="pid_kd" valueReference="42" causality="parameter" variability="fixed" initial="exact" description="Mode 4: derivative gain (&gt;= 0)">
      <Real unit="N.m.s/rad" start="60.0"/>
    </ScalarVariable>
    <!-- index 44 -->
    <ScalarVariable name="map_velocity_range" valueReference="43" causality="parameter" variability="fixed" initial="exact" description="Mode 5: desired speed of the friction map&apos;s last node (&gt; 0)">
      <Real unit="rad/s" start="0.075"/>
    </ScalarVariable>
    <!-- index 45 -->
    <ScalarVariable name="map_rate" valueReference="44" causality="parameter" variability="fixed" initial="exact" description="Mode 5: learning rate from U_hat of the friction map&apos;s nodes and of its scale of the nominal friction along the desired motion (&gt;= 0)">
      <Real unit="1/s" start="50.0"/>
    </ScalarVariable>
    <!-- index 46 -->
    <ScalarVariable name="map_leakage" valueReference="45" causality="parameter" variability="fixed" initial="exact" description="Mode 5: leakage of the friction map&apos;s nodes, and of its scale below the first node&apos;s speed (&gt;= 0)">
      <Real unit="1/s" start="2.0"/>
    </ScalarVariable>
    <!-- index 47 -->
    <ScalarVariable name="T_dob" valueReference="46" causality="output" variability="discrete" initial="calculated" description="Mode 3: disturbance observer estimate of every torque the nominal rigid body misses">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 48 -->
    <ScalarVariable name="T_map" valueReference="47" causality="output" variability="discrete" initial="calculated" description="Mode 5: learned friction map F_dir(qdot_d) + theta*T_nom, T_nom the nominal LuGre friction along the desired motion">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 49 -->
    <ScalarVariable name="velocity_source" valueReference="48" causality="parameter" variability="fixed" initial="exact" description="Velocity used by the law and every estimator: 0 = the qdot input; 1 = backward difference (q_k - q_k-1)/h of the q input (0 at the first sample); 2 = observer on the nominal rigid body fed the applied u and the LuGre friction estimate T_z_hat (modes 1, 2, 5) plus the RFNN&apos;s T_d_hat (mode 2), each clamped to +-2*T_s, corrected by the q input. With 1 and 2 the qdot input is ignored">
      <Integer min="0" max="2" start="0"/>
    </ScalarVariable>
    <!-- index 50 -->
    <ScalarVariable name="velocity_observer_bandwidth" valueReference="49" causality="parameter" variability="fixed" initial="exact" description="velocity_source = 2: the observer&apos;s triple pole (&gt; 0)">
      <Real unit="rad/s" start="50.0"/>
    </ScalarVariable>
    <!-- index 51 -->
    <ScalarVariable name="qdot_hat" valueReference="50" causality="output" variability="discrete" initial="calculated" description="Velocity the law used: the qdot input (velocity_source = 0) or its estimate">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 52 -->
    <ScalarVariable name="q_encoder_counts" valueReference="51" causality="parameter" variability="fixed" initial="exact" description="Counts per revolution of the encoder whose reading is the q input, a counter that truncates (q = N*2*pi/q_encoder_counts for a shaft within count N, as the plant&apos;s q_meas with its encoder_counts): the controller uses the middle of the count, q + pi/q_encoder_counts, which removes the reading&apos;s mean error of half a count; 0 = the q input is used as it is; contract v3">
      <Integer min="0" start="0"/>
    </ScalarVariable>
    <!-- index 53 -->
    <ScalarVariable name="bandwidth_cap" valueReference="52" causality="parameter" variability="fixed" initial="exact" description="1 = the design bandwidths follow the sample period (docs/sampling.md): beta/J capped at 1/sample_period, eta, the RFNN rates and the PID and DOB gains scaled with it, the observer&apos;s Phi*s coupling capped at 0.8/sample_period, and with velocity_source = 2 the adaptation kept below 0.9x the velocity observer&apos;s bandwidth (no change at the paper&apos;s 4 ms); 0 = the gains exactly as given; contract v3">
      <Integer min="0" max="1" start="1"/>
    </ScalarVariable>
    <!-- index 54 -->
    <ScalarVariable name="input_timing" valueReference="53" causality="parameter" variability="fixed" initial="exact" description="0 = the inputs set before doStep(t, h) are the values at t (the standard); 1 = they are the plant&apos;s values at t + h (a master that steps the plant first and passes its end-of-step outputs): the sample of that doStep&apos;s end is taken from them and its u serves [t + h, t + 2h); the inputs at the start time are those set before the first doStep; contract v3">
      <Integer min="0" max="1" start="0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="6" dependencies="1 2 3 4 5"/>
      <Unknown index="7" dependencies="3"/>
      <Unknown index="8" dependencies="1 3"/>
      <Unknown index="9" dependencies="1 2 3 4"/>
      <Unknown index="10" dependencies="1 2 3 4"/>
      <Unknown index="11" dependencies="1 2 3 4"/>
      <Unknown index="12" dependencies="1 2 3 4"/>
      <Unknown index="13" dependencies=""/>
      <Unknown index="47" dependencies="1 2 3 4"/>
      <Unknown index="48" dependencies="4 5"/>
      <Unknown index="51" dependencies="1 2"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="6" dependencies="1 2 3 4 5 14 15 17 18 19 20 21 22 23 24 25 26 27 28 30 31 32 37"/>
      <Unknown index="7" dependencies="3 15"/>
      <Unknown index="8" dependencies="1 3 15"/>
      <Unknown index="9" dependencies="1 2 3 4 15 25"/>
      <Unknown index="10" dependencies="1 2 3 4 15 17 19 25 28"/>
      <Unknown index="11" dependencies="1 2 3 4 15 17 18 19 21 22 23 24 25 28"/>
      <Unknown index="12" dependencies="1 2 3 4 14 15 31 32 37"/>
      <Unknown index="13" dependencies=""/>
      <Unknown index="47" dependencies="1 2 3 4"/>
      <Unknown index="48" dependencies="4 5"/>
      <Unknown index="51" dependencies="1 2"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
