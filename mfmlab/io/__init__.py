"""File formats: QTM 6DOF TSV exports (``qtm``) and the thesis's published tables (``tables``)."""
