<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="quarter_car" guid="{8c4e810f-3df3-4a00-8276-176fa3c9f000}"
  description="A quarter car (fo-skyhook-2018 eq. (1), (2)) written by hand for railtune's tests"
  generationTool="hand-written" variableNamingConvention="flat" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="quarter_car" providesDirectionalDerivative="@DIRECTIONAL@">
    <SourceFiles>
      <File name="quarter_car.c"/>
    </SourceFiles>
  </ModelExchange>
  <ModelVariables>
    <ScalarVariable name="m" valueReference="0" causality="parameter" variability="fixed" description="body mass [kg]">
      <Real start="30000"/>
    </ScalarVariable>
    <ScalarVariable name="k_s" valueReference="1" causality="parameter" variability="fixed" description="secondary stiffness [N/m]">
      <Real start="700000"/>
    </ScalarVariable>
    <ScalarVariable name="d" valueReference="2" causality="local" variability="continuous" initial="exact" description="z_m - z_r [m]">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="der(d)" valueReference="3" causality="local" variability="continuous" initial="calculated">
      <Real derivative="3"/>
    </ScalarVariable>
    <ScalarVariable name="v_body" valueReference="4" causality="output" variability="continuous" initial="exact" description="body velocity [m/s]">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="der(v_body)" valueReference="5" causality="local" variability="continuous" initial="calculated">
      <Real derivative="5"/>
    </ScalarVariable>
    <ScalarVariable name="v_track" valueReference="6" causality="input" variability="continuous" description="track velocity [m/s]">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="F" valueReference="7" causality="input" variability="continuous" description="actuator force [N]">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="a_body" valueReference="8" causality="output" variability="continuous" initial="calculated" description="body acceleration [m/s2]">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="defl" valueReference="9" causality="output" variability="continuous" initial="calculated" description="suspension deflection z_r - z_m [m]">
      <Real/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="5"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
    </Outputs>
    <Derivatives>
      <Unknown index="4"/>
      <Unknown index="6"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="4"/>
      <Unknown index="6"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
