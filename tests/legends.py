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
