"""Element families, one module each: DOF order, signs, integration rule and source at the top."""
