<?xml version="1.0" encoding="UTF-8"?>
<!-- Dense straight road for the memory and speed benchmarks (issue 13): 2 km, one edge. -->
<nodes>
    <node id="in" x="0.0" y="0.0"/>
    <node id="out" x="2000.0" y="0.0"/>
</nodes>
