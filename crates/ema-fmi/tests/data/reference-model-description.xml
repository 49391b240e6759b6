<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="ema" description="Aircraft electro-mechanical actuator with a planetary roller screw: motor, cascade controller, gear, roller screw with friction and clearance, structure and aerodynamic load (14 states)" instantiationToken="{6d1c0f5e-ema-fmi-3-0-reference-actuator}" generationTool="ema-fmi VERSION" version="VERSION" variableNamingConvention="flat">
  <ModelExchange modelIdentifier="ema" canGetAndSetFMUState="false" canSerializeFMUState="false" providesDirectionalDerivatives="false"/>
  <CoSimulation modelIdentifier="ema" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="false" canSerializeFMUState="false" hasEventMode="false" canReturnEarlyAfterIntermediateUpdate="false" providesIntermediateUpdate="false"/>
  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
      <DisplayUnit name="ms" factor="1000.0"/>
    </Unit>
    <Unit name="Hz">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
      <DisplayUnit name="mm" factor="1000.0"/>
      <DisplayUnit name="µm" factor="1000000.0"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
      <DisplayUnit name="mm/s" factor="1000.0"/>
    </Unit>
    <Unit name="m/s²">
      <BaseUnit m="1" s="-2"/>
      <DisplayUnit name="mm/s²" factor="1000.0"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
      <DisplayUnit name="deg" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
      <DisplayUnit name="rpm" factor="9.549296585513721"/>
      <DisplayUnit name="deg/s" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/s²">
      <BaseUnit s="-2" rad="1"/>
      <DisplayUnit name="deg/s²" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/(s·m)">
      <BaseUnit m="-1" s="-1" rad="1"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg·m²">
      <BaseUnit kg="1" m="2"/>
      <DisplayUnit name="kg·cm²" factor="10000.0"/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
      <DisplayUnit name="kN" factor="0.001"/>
    </Unit>
    <Unit name="N/s">
      <BaseUnit kg="1" m="1" s="-3"/>
      <DisplayUnit name="kN/s" factor="0.001"/>
    </Unit>
    <Unit name="N/m">
      <BaseUnit kg="1" s="-2"/>
      <DisplayUnit name="N/mm" factor="0.001"/>
      <DisplayUnit name="kN/mm" factor="1e-6"/>
    </Unit>
    <Unit name="N·s/m">
      <BaseUnit kg="1" s="-1"/>
      <DisplayUnit name="N·s/mm" factor="0.001"/>
    </Unit>
    <Unit name="N·m">
      <BaseUnit kg="1" m="2" s="-2"/>
      <DisplayUnit name="kN·m" factor="0.001"/>
    </Unit>
    <Unit name="N·m/A">
      <BaseUnit kg="1" m="2" s="-2" A="-1"/>
    </Unit>
    <Unit name="N·m·s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
    <Unit name="A">
      <BaseUnit A="1"/>
    </Unit>
    <Unit name="A/s">
      <BaseUnit s="-1" A="1"/>
    </Unit>
    <Unit name="A/rad">
      <BaseUnit A="1" rad="-1"/>
    </Unit>
    <Unit name="A·s/rad">
      <BaseUnit s="1" A="1" rad="-1"/>
    </Unit>
    <Unit name="V">
      <BaseUnit kg="1" m="2" s="-3" A="-1"/>
    </Unit>
    <Unit name="V/s">
      <BaseUnit kg="1" m="2" s="-4" A="-1"/>
    </Unit>
    <Unit name="V/A">
      <BaseUnit kg="1" m="2" s="-3" A="-2"/>
    </Unit>
    <Unit name="V/(A·s)">
      <BaseUnit kg="1" m="2" s="-4" A="-2"/>
    </Unit>
    <Unit name="V·s/rad">
      <BaseUnit kg="1" m="2" s="-2" A="-1" rad="-1"/>
    </Unit>
    <Unit name="Ω">
      <BaseUnit kg="1" m="2" s="-3" A="-2"/>
    </Unit>
    <Unit name="H">
      <BaseUnit kg="1" m="2" s="-2" A="-2"/>
    </Unit>
    <Unit name="1/K">
      <BaseUnit K="-1"/>
    </Unit>
    <Unit name="J/K">
      <BaseUnit kg="1" m="2" s="-2" K="-1"/>
    </Unit>
    <Unit name="K/W">
      <BaseUnit kg="-1" m="-2" s="3" K="1"/>
    </Unit>
    <Unit name="°C">
      <BaseUnit K="1" offset="273.15"/>
      <DisplayUnit name="K" factor="1.0" offset="273.15"/>
      <DisplayUnit name="°F" factor="1.8" offset="32.0"/>
    </Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0.0" stopTime="2.0" tolerance="1e-6" stepSize="0.001"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" description="Simulation time" unit="s" displayUnit="ms"/>
    <Float64 name="position_command" valueReference="1" causality="input" variability="continuous" description="Rod-position command (positive: rod extension)" unit="m" displayUnit="mm" start="0.0"/>
    <Float64 name="command_rate" valueReference="2" causality="input" variability="continuous" description="Slope of the position command, read by the velocity feed-forward only (controller.velocity_feedforward); 0 unless the host gives it" unit="m/s" displayUnit="mm/s" start="0.0"/>
    <Float64 name="external_force" valueReference="3" causality="input" variability="continuous" description="External hinge force at the rod, added to load.external_force (positive resists extension)" unit="N" displayUnit="kN" start="0.0"/>
    <Float64 name="motor_current" valueReference="100" causality="output" variability="continuous" description="State 1: motor_current (at rest at 0)" initial="exact" unit="A" nominal="10.0" start="0.0"/>
    <Float64 name="motor_angle" valueReference="101" causality="output" variability="continuous" description="State 2: motor_angle (at rest at 0)" initial="exact" unit="rad" displayUnit="deg" nominal="10.46150353645401" start="0.0"/>
    <Float64 name="motor_speed" valueReference="102" causality="output" variability="continuous" description="State 3: motor_speed (at rest at 0)" initial="exact" unit="rad/s" displayUnit="rpm" nominal="104.6150353645401" start="0.0"/>
    <Float64 name="housing_position" valueReference="103" causality="output" variability="continuous" description="State 4: housing_position (at rest at 0)" initial="exact" unit="m" displayUnit="mm" nominal="0.001" start="0.0"/>
    <Float64 name="housing_velocity" valueReference="104" causality="output" variability="continuous" description="State 5: housing_velocity (at rest at 0)" initial="exact" unit="m/s" displayUnit="mm/s" nominal="0.01" start="0.0"/>
    <Float64 name="nut_position" valueReference="105" causality="output" variability="continuous" description="State 6: nut_position (at rest at 0)" initial="exact" unit="m" displayUnit="mm" nominal="0.001" start="0.0"/>
    <Float64 name="nut_velocity" valueReference="106" causality="output" variability="continuous" description="State 7: nut_velocity (at rest at 0)" initial="exact" unit="m/s" displayUnit="mm/s" nominal="0.01" start="0.0"/>
    <Float64 name="rod_position" valueReference="107" causality="output" variability="continuous" description="State 8: rod_position (at rest at 0)" initial="exact" unit="m" displayUnit="mm" nominal="0.001" start="0.0"/>
    <Float64 name="rod_velocity" valueReference="108" causality="output" variability="continuous" description="State 9: rod_velocity (at rest at 0)" initial="exact" unit="m/s" displayUnit="mm/s" nominal="0.01" start="0.0"/>
    <Float64 name="surface_position" valueReference="109" causality="output" variability="continuous" description="State 10: surface_position (at rest at 0)" initial="exact" unit="m" displayUnit="mm" nominal="0.001" start="0.0"/>
    <Float64 name="surface_velocity" valueReference="110" causality="output" variability="continuous" description="State 11: surface_velocity (at rest at 0)" initial="exact" unit="m/s" displayUnit="mm/s" nominal="0.01" start="0.0"/>
    <Float64 name="speed_integrator" valueReference="111" causality="output" variability="continuous" description="State 12: speed_integrator (at rest at 0)" initial="exact" unit="A" nominal="10.0" start="0.0"/>
    <Float64 name="current_integrator" valueReference="112" causality="output" variability="continuous" description="State 13: current_integrator (at rest at 0)" initial="exact" unit="V" nominal="1.0" start="0.0"/>
    <Float64 name="filtered_force" valueReference="113" causality="output" variability="continuous" description="State 14: filtered_force (at rest at 0)" initial="exact" unit="N" displayUnit="kN" nominal="1000.0" start="0.0"/>
    <Float64 name="der(motor_current)" valueReference="200" causality="local" variability="continuous" description="Time derivative of motor_current" initial="calculated" unit="A/s" derivative="100"/>
    <Float64 name="der(motor_angle)" valueReference="201" causality="local" variability="continuous" description="Time derivative of motor_angle" initial="calculated" unit="rad/s" displayUnit="rpm" derivative="101"/>
    <Float64 name="der(motor_speed)" valueReference="202" causality="local" variability="continuous" description="Time derivative of motor_speed" initial="calculated" unit="rad/s²" displayUnit="deg/s²" derivative="102"/>
    <Float64 name="der(housing_position)" valueReference="203" causality="local" variability="continuous" description="Time derivative of housing_position" initial="calculated" unit="m/s" displayUnit="mm/s" derivative="103"/>
    <Float64 name="der(housing_velocity)" valueReference="204" causality="local" variability="continuous" description="Time derivative of housing_velocity" initial="calculated" unit="m/s²" displayUnit="mm/s²" derivative="104"/>
    <Float64 name="der(nut_position)" valueReference="205" causality="local" variability="continuous" description="Time derivative of nut_position" initial="calculated" unit="m/s" displayUnit="mm/s" derivative="105"/>
    <Float64 name="der(nut_velocity)" valueReference="206" causality="local" variability="continuous" description="Time derivative of nut_velocity" initial="calculated" unit="m/s²" displayUnit="mm/s²" derivative="106"/>
    <Float64 name="der(rod_position)" valueReference="207" causality="local" variability="continuous" description="Time derivative of rod_position" initial="calculated" unit="m/s" displayUnit="mm/s" derivative="107"/>
    <Float64 name="der(rod_velocity)" valueReference="208" causality="local" variability="continuous" description="Time derivative of rod_velocity" initial="calculated" unit="m/s²" displayUnit="mm/s²" derivative="108"/>
    <Float64 name="der(surface_position)" valueReference="209" causality="local" variability="continuous" description="Time derivative of surface_position" initial="calculated" unit="m/s" displayUnit="mm/s" derivative="109"/>
    <Float64 name="der(surface_velocity)" valueReference="210" causality="local" variability="continuous" description="Time derivative of surface_velocity" initial="calculated" unit="m/s²" displayUnit="mm/s²" derivative="110"/>
    <Float64 name="der(speed_integrator)" valueReference="211" causality="local" variability="continuous" description="Time derivative of speed_integrator" initial="calculated" unit="A/s" derivative="111"/>
    <Float64 name="der(current_integrator)" valueReference="212" causality="local" variability="continuous" description="Time derivative of current_integrator" initial="calculated" unit="V/s" derivative="112"/>
    <Float64 name="der(filtered_force)" valueReference="213" causality="local" variability="continuous" description="Time derivative of filtered_force" initial="calculated" unit="N/s" displayUnit="kN/s" derivative="113"/>
    <Float64 name="voltage" valueReference="300" causality="output" variability="continuous" description="Model signal voltage" initial="calculated" unit="V"/>
    <Float64 name="anchorage_force" valueReference="301" causality="output" variability="continuous" description="Model signal anchorage_force" initial="calculated" unit="N" displayUnit="kN"/>
    <Float64 name="contact_deflection" valueReference="302" causality="output" variability="continuous" description="Model signal contact_deflection" initial="calculated" unit="m" displayUnit="mm"/>
    <Float64 name="contact_force" valueReference="303" causality="output" variability="continuous" description="Model signal contact_force" initial="calculated" unit="N" displayUnit="kN"/>
    <Float64 name="screw_torque" valueReference="304" causality="output" variability="continuous" description="Model signal screw_torque" initial="calculated" unit="N·m" displayUnit="kN·m"/>
    <Float64 name="friction_torque" valueReference="305" causality="output" variability="continuous" description="Model signal friction_torque" initial="calculated" unit="N·m" displayUnit="kN·m"/>
    <Float64 name="motor_load_torque" valueReference="306" causality="output" variability="continuous" description="Model signal motor_load_torque" initial="calculated" unit="N·m" displayUnit="kN·m"/>
    <Float64 name="nut_rod_force" valueReference="307" causality="output" variability="continuous" description="Model signal nut_rod_force" initial="calculated" unit="N" displayUnit="kN"/>
    <Float64 name="transmission_force" valueReference="308" causality="output" variability="continuous" description="Model signal transmission_force" initial="calculated" unit="N" displayUnit="kN"/>
    <Float64 name="motor_position" valueReference="309" causality="output" variability="continuous" description="Model signal motor_position" initial="calculated" unit="m" displayUnit="mm"/>
    <Float64 name="measured_position" valueReference="310" causality="output" variability="continuous" description="Model signal measured_position" initial="calculated" unit="m" displayUnit="mm"/>
    <Float64 name="position_error" valueReference="311" causality="output" variability="continuous" description="Model signal position_error" initial="calculated" unit="m" displayUnit="mm"/>
    <Float64 name="speed_demand" valueReference="312" causality="output" variability="continuous" description="Model signal speed_demand" initial="calculated" unit="rad/s" displayUnit="rpm"/>
    <Float64 name="current_demand" valueReference="313" causality="output" variability="continuous" description="Model signal current_demand" initial="calculated" unit="A"/>
    <Float64 name="aero_force" valueReference="314" causality="output" variability="continuous" description="Model signal aero_force" initial="calculated" unit="N" displayUnit="kN"/>
    <Float64 name="motor.resistance" valueReference="1000" causality="parameter" variability="fixed" description="winding resistance R; from 1e-6 to 1e4" initial="exact" unit="Ω" min="1e-6" max="10000.0" start="1.0"/>
    <Float64 name="motor.inductance" valueReference="1001" causality="parameter" variability="fixed" description="winding inductance L; from 1e-9 to 10" initial="exact" unit="H" min="1e-9" max="10.0" start="0.01"/>
    <Float64 name="motor.back_emf_constant" valueReference="1002" causality="parameter" variability="fixed" description="back-EMF constant Ke (article: 0.25 V/(rad/s)); &gt; 0" initial="exact" unit="V·s/rad" start="0.25"/>
    <Float64 name="motor.torque_constant" valueReference="1003" causality="parameter" variability="fixed" description="torque constant Kt; &gt; 0" initial="exact" unit="N·m/A" start="0.179"/>
    <Float64 name="motor.rotor_inertia" valueReference="1004" causality="parameter" variability="fixed" description="rotor inertia Jm; from 1e-10 to 10" initial="exact" unit="kg·m²" displayUnit="kg·cm²" min="1e-10" max="10.0" start="0.001"/>
    <Float64 name="motor.viscous_friction" valueReference="1005" causality="parameter" variability="fixed" description="rotor viscous friction Bm (article: 0.002 N·m/rpm = 0.0190986 N·m·s/rad); &gt;= 0" initial="exact" unit="N·m·s/rad" min="0.0" start="0.01909859317102744"/>
    <Float64 name="controller.position_gain" valueReference="1006" causality="parameter" variability="tunable" description="position-loop gain Kp: motor-speed demand per m of error (article: 143 per mm); &gt; 0" initial="exact" unit="rad/(s·m)" start="143000.0"/>
    <Float64 name="controller.speed_kp" valueReference="1007" causality="parameter" variability="tunable" description="speed-loop proportional gain Kv: current demand per rad/s of speed error; &gt;= 0" initial="exact" unit="A·s/rad" min="0.0" start="0.5"/>
    <Float64 name="controller.speed_ki" valueReference="1008" causality="parameter" variability="tunable" description="speed-loop integral gain Kvi (0 = proportional loop, as in the article); &gt;= 0" initial="exact" unit="A/rad" min="0.0" start="0.0"/>
    <Float64 name="controller.current_kp" valueReference="1009" causality="parameter" variability="tunable" description="current-loop proportional gain Kip; &gt;= 0" initial="exact" unit="V/A" min="0.0" start="20.0"/>
    <Float64 name="controller.current_ki" valueReference="1010" causality="parameter" variability="tunable" description="current-loop integral gain Kii; &gt;= 0" initial="exact" unit="V/(A·s)" min="0.0" start="2000.0"/>
    <Float64 name="controller.voltage_limit" valueReference="1011" causality="parameter" variability="tunable" description="drive voltage limit: V is clamped to ±limit; &gt; 0" initial="exact" unit="V" start="250.0"/>
    <Float64 name="controller.current_limit" valueReference="1012" causality="parameter" variability="tunable" description="current-demand limit: the demand is clamped to ±limit; &gt; 0" initial="exact" unit="A" start="70.0"/>
    <String name="controller.position_sensor" valueReference="1013" causality="parameter" variability="fixed" description="position feedback; &quot;motor&quot; (resolver, x = r·θm) or &quot;lvdt&quot; (rod relative to housing, x = xr − xh)" initial="exact">
      <Start value="motor"/>
    </String>
    <Boolean name="controller.velocity_feedforward" valueReference="1014" causality="parameter" variability="tunable" description="add the command&#39;s slope / r to the speed demand; true or false" initial="exact" start="false"/>
    <Boolean name="controller.force_feedback" valueReference="1015" causality="parameter" variability="tunable" description="add the filtered transmission force · r/(η·Kt) to the current demand; true or false" initial="exact" start="false"/>
    <Float64 name="controller.force_filter_hz" valueReference="1016" causality="parameter" variability="tunable" description="cut-off of the force-feedback first-order low-pass; &gt; 0" initial="exact" unit="Hz" start="5.0"/>
    <Float64 name="gear.ratio" valueReference="1017" causality="parameter" variability="fixed" description="reduction ratio N, motor turns per screw turn; &gt; 0" initial="exact" start="3.33"/>
    <Float64 name="gear.efficiency" valueReference="1018" causality="parameter" variability="fixed" description="gear efficiency η, in the direction of power flow; in (0, 1]" initial="exact" max="1.0" start="0.98"/>
    <Float64 name="prsm.nominal_diameter" valueReference="1019" causality="parameter" variability="fixed" description="screw nominal diameter (documentary, not used by the model); &gt; 0" initial="exact" unit="m" displayUnit="mm" start="0.02"/>
    <Float64 name="prsm.lead" valueReference="1020" causality="parameter" variability="fixed" description="nut travel per screw revolution l; from 1e-6 to 1" initial="exact" unit="m" displayUnit="mm" min="1e-6" max="1.0" start="0.002"/>
    <Float64 name="prsm.contact_stiffness" valueReference="1021" causality="parameter" variability="fixed" description="axial screw-nut contact stiffness kc; from 100 to 1e14" initial="exact" unit="N/m" displayUnit="N/mm" min="100.0" max="100000000000000.0" start="100000000.0"/>
    <Float64 name="prsm.contact_damping" valueReference="1022" causality="parameter" variability="fixed" description="axial screw-nut contact damping cc; from 0 to 1e12" initial="exact" unit="N·s/m" displayUnit="N·s/mm" min="0.0" max="1000000000000.0" start="8944.0"/>
    <Float64 name="prsm.clearance" valueReference="1023" causality="parameter" variability="fixed" description="total axial clearance b (dead-zone half gap = b/2); from 0 to 0.01" initial="exact" unit="m" displayUnit="mm" min="0.0" max="0.01" start="2e-6"/>
    <Float64 name="prsm.coulomb_torque" valueReference="1024" causality="parameter" variability="fixed" description="Coulomb friction torque Tc on the screw; &gt;= 0" initial="exact" unit="N·m" displayUnit="kN·m" min="0.0" start="0.05"/>
    <Float64 name="prsm.stribeck_torque" valueReference="1025" causality="parameter" variability="fixed" description="Stribeck (breakaway) friction torque Ts; &gt;= 0" initial="exact" unit="N·m" displayUnit="kN·m" min="0.0" start="0.03"/>
    <Float64 name="prsm.stribeck_speed" valueReference="1026" causality="parameter" variability="fixed" description="Stribeck motor speed ωs; &gt; 0" initial="exact" unit="rad/s" displayUnit="rpm" start="10.0"/>
    <Float64 name="prsm.load_friction_c" valueReference="1027" causality="parameter" variability="fixed" description="load-dependent friction coefficient c (&gt;= |d|); &gt;= 0" initial="exact" min="0.0" start="0.08"/>
    <Float64 name="prsm.load_friction_d" valueReference="1028" causality="parameter" variability="fixed" description="load-dependent friction asymmetry d (|d| &lt;= c); finite" initial="exact" start="0.02"/>
    <Float64 name="prsm.sign_regularization_speed" valueReference="1029" causality="parameter" variability="fixed" description="width ε of the regularised sign tanh(ωm/ε); &gt; 0" initial="exact" unit="rad/s" displayUnit="rpm" start="0.01"/>
    <Float64 name="structure.nut_mass" valueReference="1030" causality="parameter" variability="fixed" description="nut mass mn; from 1e-6 to 1e5" initial="exact" unit="kg" min="1e-6" max="100000.0" start="3.0"/>
    <Float64 name="structure.nut_rod_stiffness" valueReference="1031" causality="parameter" variability="fixed" description="nut-rod connection stiffness knr (article&#39;s K_Z3); from 100 to 1e14" initial="exact" unit="N/m" displayUnit="N/mm" min="100.0" max="100000000000000.0" start="100000000.0"/>
    <Float64 name="structure.nut_rod_damping" valueReference="1032" causality="parameter" variability="fixed" description="nut-rod connection damping cnr; from 0 to 1e12" initial="exact" unit="N·s/m" displayUnit="N·s/mm" min="0.0" max="1000000000000.0" start="8944.0"/>
    <Float64 name="structure.rod_mass" valueReference="1033" causality="parameter" variability="fixed" description="output rod mass mr; from 1e-6 to 1e5" initial="exact" unit="kg" min="1e-6" max="100000.0" start="5.0"/>
    <Float64 name="structure.anchorage_stiffness" valueReference="1034" causality="parameter" variability="fixed" description="housing-airframe anchorage stiffness Ka (K_Z1); from 100 to 1e14" initial="exact" unit="N/m" displayUnit="N/mm" min="100.0" max="100000000000000.0" start="14000000.0"/>
    <Float64 name="structure.anchorage_damping" valueReference="1035" causality="parameter" variability="fixed" description="anchorage damping Ca; from 0 to 1e12" initial="exact" unit="N·s/m" displayUnit="N·s/mm" min="0.0" max="1000000000000.0" start="334.0"/>
    <Float64 name="structure.housing_mass" valueReference="1036" causality="parameter" variability="fixed" description="housing mass mh; from 1e-6 to 1e5" initial="exact" unit="kg" min="1e-6" max="100000.0" start="20.0"/>
    <Float64 name="structure.transmission_stiffness" valueReference="1037" causality="parameter" variability="fixed" description="rod-surface transmission stiffness Kts (K_Z2); from 100 to 1e14" initial="exact" unit="N/m" displayUnit="N/mm" min="100.0" max="100000000000000.0" start="14000000.0"/>
    <Float64 name="structure.transmission_damping" valueReference="1038" causality="parameter" variability="fixed" description="transmission damping Cts; from 0 to 1e12" initial="exact" unit="N·s/m" displayUnit="N·s/mm" min="0.0" max="1000000000000.0" start="3347.0"/>
    <Float64 name="structure.surface_inertia" valueReference="1039" causality="parameter" variability="fixed" description="control-surface inertia J about the hinge; from 1e-8 to 1e6" initial="exact" unit="kg·m²" displayUnit="kg·cm²" min="1e-8" max="1000000.0" start="20.0"/>
    <Float64 name="structure.surface_arm" valueReference="1040" causality="parameter" variability="fixed" description="lever arm, surface angle = xs / arm (mass = J / arm²); from 1e-4 to 10" initial="exact" unit="m" displayUnit="mm" min="0.0001" max="10.0" start="0.1"/>
    <Float64 name="structure.aero_stiffness" valueReference="1041" causality="parameter" variability="fixed" description="aerodynamic hinge stiffness k_aero at the rod; from 0 to 1e14" initial="exact" unit="N/m" displayUnit="N/mm" min="0.0" max="100000000000000.0" start="100000.0"/>
    <Float64 name="load.external_force" valueReference="1042" causality="parameter" variability="tunable" description="constant external hinge force F_ext at the rod (positive resists extension); finite" initial="exact" unit="N" displayUnit="kN" start="0.0"/>
    <Boolean name="thermal.enabled" valueReference="1043" causality="parameter" variability="fixed" description="winding thermal network in the model (adds two states; on in fault and mission runs); true or false" initial="exact" start="false"/>
    <Float64 name="thermal.ambient_temperature" valueReference="1044" causality="parameter" variability="fixed" description="ambient, and every temperature&#39;s start; finite" initial="exact" unit="°C" start="20.0"/>
    <Float64 name="thermal.winding_capacitance" valueReference="1045" causality="parameter" variability="fixed" description="winding heat capacity Cw; &gt; 0" initial="exact" unit="J/K" start="200.0"/>
    <Float64 name="thermal.housing_capacitance" valueReference="1046" causality="parameter" variability="fixed" description="housing heat capacity Ch; &gt; 0" initial="exact" unit="J/K" start="2700.0"/>
    <Float64 name="thermal.winding_to_housing_resistance" valueReference="1047" causality="parameter" variability="fixed" description="thermal resistance winding → housing Rwh; &gt; 0" initial="exact" unit="K/W" start="0.4"/>
    <Float64 name="thermal.housing_to_ambient_resistance" valueReference="1048" causality="parameter" variability="fixed" description="thermal resistance housing → ambient Rha; &gt; 0" initial="exact" unit="K/W" start="0.8"/>
    <Float64 name="thermal.temperature_coefficient" valueReference="1049" causality="parameter" variability="fixed" description="α of R(T) = R20·(1 + α(T − 20 °C)), copper 0.00393; from -1e-3 to 0.01" initial="exact" unit="1/K" min="-0.001" max="0.01" start="0.00393"/>
    <Float64 name="thermal.insulation_limit" valueReference="1050" causality="parameter" variability="fixed" description="insulation class limit (class F: 155); finite and above thermal.ambient_temperature" initial="exact" unit="°C" start="155.0"/>
    <Float64 name="solver.relative_tolerance" valueReference="2000" causality="parameter" variability="fixed" description="Relative tolerance of ema&#39;s TR-BDF2 inside the FMU&#39;s DoStep (Co-Simulation); a tolerance the host gives (fmi3EnterInitializationMode, fmi2SetupExperiment) replaces it" initial="exact" start="0.001"/>
    <Float64 name="solver.absolute_tolerance" valueReference="2001" causality="parameter" variability="fixed" description="Absolute tolerance of ema&#39;s TR-BDF2 inside the FMU&#39;s DoStep (Co-Simulation; states are SI); a tolerance the host gives (fmi3EnterInitializationMode, fmi2SetupExperiment) sets it to that tolerance times solver.absolute_tolerance / solver.relative_tolerance" initial="exact" start="1e-6"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="100"/>
    <Output valueReference="101"/>
    <Output valueReference="102"/>
    <Output valueReference="103"/>
    <Output valueReference="104"/>
    <Output valueReference="105"/>
    <Output valueReference="106"/>
    <Output valueReference="107"/>
    <Output valueReference="108"/>
    <Output valueReference="109"/>
    <Output valueReference="110"/>
    <Output valueReference="111"/>
    <Output valueReference="112"/>
    <Output valueReference="113"/>
    <Output valueReference="300"/>
    <Output valueReference="301"/>
    <Output valueReference="302"/>
    <Output valueReference="303"/>
    <Output valueReference="304"/>
    <Output valueReference="305"/>
    <Output valueReference="306"/>
    <Output valueReference="307"/>
    <Output valueReference="308"/>
    <Output valueReference="309"/>
    <Output valueReference="310"/>
    <Output valueReference="311"/>
    <Output valueReference="312"/>
    <Output valueReference="313"/>
    <Output valueReference="314"/>
    <ContinuousStateDerivative valueReference="200"/>
    <ContinuousStateDerivative valueReference="201"/>
    <ContinuousStateDerivative valueReference="202"/>
    <ContinuousStateDerivative valueReference="203"/>
    <ContinuousStateDerivative valueReference="204"/>
    <ContinuousStateDerivative valueReference="205"/>
    <ContinuousStateDerivative valueReference="206"/>
    <ContinuousStateDerivative valueReference="207"/>
    <ContinuousStateDerivative valueReference="208"/>
    <ContinuousStateDerivative valueReference="209"/>
    <ContinuousStateDerivative valueReference="210"/>
    <ContinuousStateDerivative valueReference="211"/>
    <ContinuousStateDerivative valueReference="212"/>
    <ContinuousStateDerivative valueReference="213"/>
    <InitialUnknown valueReference="200"/>
    <InitialUnknown valueReference="201"/>
    <InitialUnknown valueReference="202"/>
    <InitialUnknown valueReference="203"/>
    <InitialUnknown valueReference="204"/>
    <InitialUnknown valueReference="205"/>
    <InitialUnknown valueReference="206"/>
    <InitialUnknown valueReference="207"/>
    <InitialUnknown valueReference="208"/>
    <InitialUnknown valueReference="209"/>
    <InitialUnknown valueReference="210"/>
    <InitialUnknown valueReference="211"/>
    <InitialUnknown valueReference="212"/>
    <InitialUnknown valueReference="213"/>
    <InitialUnknown valueReference="300"/>
    <InitialUnknown valueReference="301"/>
    <InitialUnknown valueReference="302"/>
    <InitialUnknown valueReference="303"/>
    <InitialUnknown valueReference="304"/>
    <InitialUnknown valueReference="305"/>
    <InitialUnknown valueReference="306"/>
    <InitialUnknown valueReference="307"/>
    <InitialUnknown valueReference="308"/>
    <InitialUnknown valueReference="309"/>
    <InitialUnknown valueReference="310"/>
    <InitialUnknown valueReference="311"/>
    <InitialUnknown valueReference="312"/>
    <InitialUnknown valueReference="313"/>
    <InitialUnknown valueReference="314"/>
  </ModelStructure>
</fmiModelDescription>
