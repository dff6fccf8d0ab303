<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Airship"
  guid="{5a1c0e7e-2b9d-4c38-9e61-a17c0d3f7b42}"
  description="Minimal airship for coupling tests of Tether.fmu: a neutrally buoyant point mass held on station by a PD controller, loaded by the tether force, hull drag in the wind and a constant disturbance"
  generationTool="hand-written (tests/airship)" variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="airship" needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false"
    maxOutputDerivativeOrder="0" canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true"
    providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="J"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="kg/m3"><BaseUnit kg="1" m="-3"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="m2"><BaseUnit m="2"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="life-cycle events"/>
    <Category name="logStatusError" description="messages with status fmi2Error"/>
    <Category name="logAll" description="all messages"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="300" stepSize="0.02"/>
  <ModelVariables>
    <!-- 1 --><ScalarVariable name="force.fx" valueReference="0" description="force of the tether on the airship, x" causality="input" variability="continuous"><Real unit="N" start="0"/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="force.fy" valueReference="1" description="force of the tether on the airship, y" causality="input" variability="continuous"><Real unit="N" start="0"/></ScalarVariable>
    <!-- 3 --><ScalarVariable name="force.fz" valueReference="2" description="force of the tether on the airship, z" causality="input" variability="continuous"><Real unit="N" start="0"/></ScalarVariable>
    <!-- 4 --><ScalarVariable name="wind.vx" valueReference="3" description="wind (air velocity) at the hull, x" causality="input" variability="continuous"><Real unit="m/s" start="0"/></ScalarVariable>
    <!-- 5 --><ScalarVariable name="wind.vy" valueReference="4" description="wind (air velocity) at the hull, y" causality="input" variability="continuous"><Real unit="m/s" start="0"/></ScalarVariable>
    <!-- 6 --><ScalarVariable name="wind.vz" valueReference="5" description="wind (air velocity) at the hull, z" causality="input" variability="continuous"><Real unit="m/s" start="0"/></ScalarVariable>
    <!-- 7 --><ScalarVariable name="x" valueReference="6" description="position, x" causality="output" variability="continuous" initial="calculated"><Real unit="m"/></ScalarVariable>
    <!-- 8 --><ScalarVariable name="y" valueReference="7" description="position, y" causality="output" variability="continuous" initial="calculated"><Real unit="m"/></ScalarVariable>
    <!-- 9 --><ScalarVariable name="z" valueReference="8" description="altitude (z up)" causality="output" variability="continuous" initial="calculated"><Real unit="m"/></ScalarVariable>
    <!-- 10 --><ScalarVariable name="vx" valueReference="9" description="velocity, x" causality="output" variability="continuous" initial="calculated"><Real unit="m/s"/></ScalarVariable>
    <!-- 11 --><ScalarVariable name="vy" valueReference="10" description="velocity, y" causality="output" variability="continuous" initial="calculated"><Real unit="m/s"/></ScalarVariable>
    <!-- 12 --><ScalarVariable name="vz" valueReference="11" description="velocity, z" causality="output" variability="continuous" initial="calculated"><Real unit="m/s"/></ScalarVariable>
    <!-- 13 --><ScalarVariable name="ax" valueReference="12" description="acceleration, x (from the current inputs)" causality="output" variability="continuous" initial="calculated"><Real unit="m/s2"/></ScalarVariable>
    <!-- 14 --><ScalarVariable name="ay" valueReference="13" description="acceleration, y (from the current inputs)" causality="output" variability="continuous" initial="calculated"><Real unit="m/s2"/></ScalarVariable>
    <!-- 15 --><ScalarVariable name="az" valueReference="14" description="acceleration, z (from the current inputs)" causality="output" variability="continuous" initial="calculated"><Real unit="m/s2"/></ScalarVariable>
    <!-- 16 --><ScalarVariable name="control.fx" valueReference="15" description="station-keeping controller force, x" causality="output" variability="continuous" initial="calculated"><Real unit="N"/></ScalarVariable>
    <!-- 17 --><ScalarVariable name="control.fy" valueReference="16" description="station-keeping controller force, y" causality="output" variability="continuous" initial="calculated"><Real unit="N"/></ScalarVariable>
    <!-- 18 --><ScalarVariable name="control.fz" valueReference="17" description="station-keeping controller force, z" causality="output" variability="continuous" initial="calculated"><Real unit="N"/></ScalarVariable>
    <!-- 19 --><ScalarVariable name="drag.fx" valueReference="18" description="aerodynamic drag on the hull, x" causality="output" variability="continuous" initial="calculated"><Real unit="N"/></ScalarVariable>
    <!-- 20 --><ScalarVariable name="drag.fy" valueReference="19" description="aerodynamic drag on the hull, y" causality="output" variability="continuous" initial="calculated"><Real unit="N"/></ScalarVariable>
    <!-- 21 --><ScalarVariable name="drag.fz" valueReference="20" description="aerodynamic drag on the hull, z" causality="output" variability="continuous" initial="calculated"><Real unit="N"/></ScalarVariable>
    <!-- 22 --><ScalarVariable name="work.tether" valueReference="21" description="work done on the airship by the tether force since initialization" causality="output" variability="continuous" initial="calculated"><Real unit="J"/></ScalarVariable>
    <!-- 23 --><ScalarVariable name="work.control" valueReference="22" description="work done on the airship by the controller since initialization" causality="output" variability="continuous" initial="calculated"><Real unit="J"/></ScalarVariable>
    <!-- 24 --><ScalarVariable name="work.drag" valueReference="23" description="work done on the airship by hull drag since initialization" causality="output" variability="continuous" initial="calculated"><Real unit="J"/></ScalarVariable>
    <!-- 25 --><ScalarVariable name="work.disturbance" valueReference="24" description="work done on the airship by the disturbance force since initialization" causality="output" variability="continuous" initial="calculated"><Real unit="J"/></ScalarVariable>
    <!-- 26 --><ScalarVariable name="mass" valueReference="25" description="airship mass (neutrally buoyant: buoyancy cancels its weight)" causality="parameter" variability="fixed" initial="exact"><Real unit="kg" min="1e-6" max="1e12" start="2000"/></ScalarVariable>
    <!-- 27 --><ScalarVariable name="station.x" valueReference="26" description="station to hold, x" causality="parameter" variability="tunable" initial="exact"><Real unit="m" min="-1e9" max="1e9" start="0"/></ScalarVariable>
    <!-- 28 --><ScalarVariable name="station.y" valueReference="27" description="station to hold, y" causality="parameter" variability="tunable" initial="exact"><Real unit="m" min="-1e9" max="1e9" start="0"/></ScalarVariable>
    <!-- 29 --><ScalarVariable name="station.z" valueReference="28" description="station to hold, altitude" causality="parameter" variability="tunable" initial="exact"><Real unit="m" min="-1e9" max="1e9" start="3000"/></ScalarVariable>
    <!-- 30 --><ScalarVariable name="control.omega" valueReference="29" description="controller natural frequency (stiffness m omega^2)" causality="parameter" variability="tunable" initial="exact"><Real unit="rad/s" min="0" max="100" start="0.1"/></ScalarVariable>
    <!-- 31 --><ScalarVariable name="control.zeta" valueReference="30" description="controller damping ratio (damping 2 zeta omega m)" causality="parameter" variability="tunable" initial="exact"><Real min="0" max="100" start="0.7"/></ScalarVariable>
    <!-- 32 --><ScalarVariable name="control.feedforward_fz" valueReference="31" description="constant upward force added by the controller (e.g. the tether's static weight)" causality="parameter" variability="tunable" initial="exact"><Real unit="N" min="-1e12" max="1e12" start="0"/></ScalarVariable>
    <!-- 33 --><ScalarVariable name="disturbance.fx" valueReference="32" description="constant external force, x" causality="parameter" variability="tunable" initial="exact"><Real unit="N" min="-1e12" max="1e12" start="0"/></ScalarVariable>
    <!-- 34 --><ScalarVariable name="disturbance.fy" valueReference="33" description="constant external force, y" causality="parameter" variability="tunable" initial="exact"><Real unit="N" min="-1e12" max="1e12" start="0"/></ScalarVariable>
    <!-- 35 --><ScalarVariable name="disturbance.fz" valueReference="34" description="constant external force, z" causality="parameter" variability="tunable" initial="exact"><Real unit="N" min="-1e12" max="1e12" start="0"/></ScalarVariable>
    <!-- 36 --><ScalarVariable name="hull.cd_area" valueReference="35" description="hull drag coefficient times reference area" causality="parameter" variability="tunable" initial="exact"><Real unit="m2" min="0" max="1e6" start="5"/></ScalarVariable>
    <!-- 37 --><ScalarVariable name="air.density" valueReference="36" description="air density at the hull (ISA at 3000 m: 0.909)" causality="parameter" variability="tunable" initial="exact"><Real unit="kg/m3" min="0" max="100" start="0.909"/></ScalarVariable>
    <!-- 38 --><ScalarVariable name="initial.x" valueReference="37" description="initial position, x" causality="parameter" variability="fixed" initial="exact"><Real unit="m" min="-1e9" max="1e9" start="0"/></ScalarVariable>
    <!-- 39 --><ScalarVariable name="initial.y" valueReference="38" description="initial position, y" causality="parameter" variability="fixed" initial="exact"><Real unit="m" min="-1e9" max="1e9" start="0"/></ScalarVariable>
    <!-- 40 --><ScalarVariable name="initial.z" valueReference="39" description="initial altitude" causality="parameter" variability="fixed" initial="exact"><Real unit="m" min="-1e9" max="1e9" start="3000"/></ScalarVariable>
    <!-- 41 --><ScalarVariable name="initial.vx" valueReference="40" description="initial velocity, x" causality="parameter" variability="fixed" initial="exact"><Real unit="m/s" min="-1e6" max="1e6" start="0"/></ScalarVariable>
    <!-- 42 --><ScalarVariable name="initial.vy" valueReference="41" description="initial velocity, y" causality="parameter" variability="fixed" initial="exact"><Real unit="m/s" min="-1e6" max="1e6" start="0"/></ScalarVariable>
    <!-- 43 --><ScalarVariable name="initial.vz" valueReference="42" description="initial velocity, z" causality="parameter" variability="fixed" initial="exact"><Real unit="m/s" min="-1e6" max="1e6" start="0"/></ScalarVariable>
    <!-- 44 --><ScalarVariable name="solver.max_substep" valueReference="43" description="longest RK4 substep inside fmi2DoStep" causality="parameter" variability="fixed" initial="exact"><Real unit="s" min="1e-6" max="1" start="0.005"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies="1 4 5 6"/>
      <Unknown index="14" dependencies="2 4 5 6"/>
      <Unknown index="15" dependencies="3 4 5 6"/>
      <Unknown index="16" dependencies=""/>
      <Unknown index="17" dependencies=""/>
      <Unknown index="18" dependencies=""/>
      <Unknown index="19" dependencies="4 5 6"/>
      <Unknown index="20" dependencies="4 5 6"/>
      <Unknown index="21" dependencies="4 5 6"/>
      <Unknown index="22" dependencies=""/>
      <Unknown index="23" dependencies=""/>
      <Unknown index="24" dependencies=""/>
      <Unknown index="25" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="14"/>
      <Unknown index="15"/>
      <Unknown index="16"/>
      <Unknown index="17"/>
      <Unknown index="18"/>
      <Unknown index="19"/>
      <Unknown index="20"/>
      <Unknown index="21"/>
      <Unknown index="22"/>
      <Unknown index="23"/>
      <Unknown index="24"/>
      <Unknown index="25"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
