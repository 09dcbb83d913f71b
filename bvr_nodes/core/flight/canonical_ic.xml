<?xml version="1.0"?>
<!-- Loaded before every Aircraft.reset (core/flight/aircraft.py): JSBSim's IC setters start from
     the IC's previous values, so without it the same initial conditions give a start that
     depends, in its last bits, on what flew before. This is the state a new FGFDMExec starts
     with: on the WGS-84 semimajor axis (ft) at latitude and longitude 0, level, at rest. -->
<initialize name="canonical" version="2.0">
  <position frame="ECEF" unit="FT"><x>20925646.32546</x><y>0.0</y><z>0.0</z></position>
  <orientation frame="LOCAL" unit="RAD"><roll>0.0</roll><pitch>0.0</pitch><yaw>0.0</yaw></orientation>
  <velocity frame="LOCAL" unit="FT/SEC"><x>0.0</x><y>0.0</y><z>0.0</z></velocity>
  <attitude_rate frame="BODY" unit="RAD/SEC"><roll>0.0</roll><pitch>0.0</pitch><yaw>0.0</yaw></attitude_rate>
</initialize>
