"""In-house finite elements for the BRM telescopes: meshes, elements, assembly, the
cantilever attachment at point A and the fixed-interface modes with their Eq 12–13 coupling."""
