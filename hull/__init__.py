"""prctl.hull: any ship from its hull (the paper's Section 3).

Hull geometry (offsets, panel meshes), hydrostatics at any position in calm water or a head wave, GZ and GM in
waves, and the paper's restoring and hull-wave coefficients (Tables 2-5, 12-15) computed for a hull, as a
coefficient source for the core model. Imports only the core (``prctl.*``).
"""
