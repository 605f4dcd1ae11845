<?xml version="1.0" encoding="UTF-8"?>
<!-- 3 lanes at 20 m/s (72 km/h): at 0.1 veh/m the inflow that keeps the density is 2 veh/s,
     0.67 veh/s per lane, below the lane capacity of SUMO's Krauss model at this speed (our choice). -->
<edges>
    <edge id="road" from="in" to="out" numLanes="3" speed="20.0" priority="3"/>
</edges>
