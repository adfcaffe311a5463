<?xml version="1.0" encoding="UTF-8"?>
<!-- The one list of units of every vsensor FMU.  The build copies into each
     modelDescription.xml the units that FMU uses. -->
<UnitDefinitions>
  <Unit name="s"><BaseUnit s="1"/></Unit>
  <Unit name="m"><BaseUnit m="1"/></Unit>
  <Unit name="m/s"><BaseUnit m="1" s="-1"/><DisplayUnit name="km/h" factor="3.6"/></Unit>
  <Unit name="m/s2"><BaseUnit m="1" s="-2"/><DisplayUnit name="g" factor="0.10197162129779283"/></Unit>
  <Unit name="m/s3"><BaseUnit m="1" s="-3"/></Unit>
  <Unit name="rad"><BaseUnit rad="1"/><DisplayUnit name="deg" factor="57.29577951308232"/></Unit>
  <Unit name="rad/s"><BaseUnit rad="1" s="-1"/><DisplayUnit name="deg/s" factor="57.29577951308232"/></Unit>
  <Unit name="rad/s2"><BaseUnit rad="1" s="-2"/><DisplayUnit name="deg/s2" factor="57.29577951308232"/></Unit>
  <Unit name="1/m"><BaseUnit m="-1"/></Unit>
  <Unit name="1/s"><BaseUnit s="-1"/></Unit>
  <Unit name="Hz"><BaseUnit s="-1"/></Unit>
  <Unit name="kg"><BaseUnit kg="1"/></Unit>
  <Unit name="kg.m2"><BaseUnit kg="1" m="2"/></Unit>
  <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/><DisplayUnit name="kN" factor="0.001"/></Unit>
  <Unit name="N/m"><BaseUnit kg="1" s="-2"/><DisplayUnit name="kN/m" factor="0.001"/></Unit>
  <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
  <Unit name="N/rad"><BaseUnit kg="1" m="1" s="-2" rad="-1"/></Unit>
  <Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
  <Unit name="N.m/s"><BaseUnit kg="1" m="2" s="-3"/></Unit>
  <Unit name="N.m/rad"><BaseUnit kg="1" m="2" s="-2" rad="-1"/></Unit>
  <Unit name="N.m.s/rad"><BaseUnit kg="1" m="2" s="-1" rad="-1"/></Unit>
  <Unit name="N.m/A"><BaseUnit kg="1" m="2" s="-2" A="-1"/></Unit>
  <Unit name="A"><BaseUnit A="1"/></Unit>
  <Unit name="A/s"><BaseUnit A="1" s="-1"/></Unit>
  <Unit name="m2"><BaseUnit m="2"/></Unit>
  <Unit name="kg/m3"><BaseUnit kg="1" m="-3"/></Unit>
  <Unit name="N.s"><BaseUnit kg="1" m="1" s="-1"/></Unit>
  <Unit name="rad.s2/m"><BaseUnit rad="1" s="2" m="-1"/><DisplayUnit name="deg/g" factor="561.8796561619687"/></Unit>
  <Unit name="s2/m"><BaseUnit s="2" m="-1"/></Unit>
  <Unit name="s6/m3"><BaseUnit s="6" m="-3"/></Unit>
  <Unit name="1"><BaseUnit/></Unit>
</UnitDefinitions>
