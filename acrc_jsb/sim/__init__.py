"""The plant: the JSBSim adapter, the property catalogue, airframes and profiles, disturbances and faults."""
