"""flapcosim.linkage: planar flap linkage with clearance joints and a flexible auxiliary rod ([A24]).

Pure physics (numpy/scipy/numba, relative imports only: shipped inside Linkage.fmu as
`flap_linkage`). Entry point: `model.LinkageModel`; see docs/linkage.md.
"""
