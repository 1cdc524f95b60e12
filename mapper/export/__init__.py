"""Writers of finished floor plans: JSON (floorplan/1), SVG, DXF. They read results and never feed back."""
