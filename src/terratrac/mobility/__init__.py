"""Layer 3: mobility over terrain cells: slopes of a DEM and ``traverse`` for every cell.

* :mod:`terratrac.mobility.slope`: slope along a heading and steepest slope of
  a DEM block, with metres per degree by latitude in a geographic CRS;
* :mod:`terratrac.mobility.cells`: :class:`~terratrac.mobility.cells.MobilityModel`,
  the go/no-go, margin, deciding limit, speed made good and P(go) of arrays
  of cells, equal to :func:`~terratrac.traversability.traverse` cell by cell.

No I/O here: the chunked, distributed map over GeoTIFFs is :mod:`terratrac.maps`.
"""

from terratrac.mobility.cells import CellAnswers, MobilityModel, SpeedTable
from terratrac.mobility.slope import Slopes, metres_per_degree, slopes_deg

__all__ = [
    "CellAnswers",
    "MobilityModel",
    "Slopes",
    "SpeedTable",
    "metres_per_degree",
    "slopes_deg",
]
