"""Legend texts shared by the tests."""

#: The example legend: a strong road, an isotropic orchard, an impassable lake.
EXAMPLE_LEGEND = """\
units:
  - value: 1
    name: road
    colour: "#7f7f7f"
    anisotropy: strong
    eigenvalues: [5, -3]
    azimuth: 45
  - value: 2
    name: orchard
    anisotropy: isotropic
    eigenvalue: 50
  - value: 3
    name: lake
    impassable: true
nodata: impassable
"""

#: Isotropic ground (eigenvalue 4: a cost of 2 per metre) around an impassable lake.
GROUND_AND_LAKE = """\
units:
  - value: 1
    name: ground
    anisotropy: isotropic
    eigenvalue: 4
  - value: 3
    name: lake
    impassable: true
nodata: impassable
"""
