"""The synthetic building world: specs, geometry, rendering, sensor model, tours, ground truth."""
