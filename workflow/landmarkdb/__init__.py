"""landmarkdb: landmark databases for view-based robot navigation.

Pure algorithms on arrays and Arrow tables; Snakemake and Parquet live only at the edges
(``workflow/rules`` and ``workflow/scripts``).
"""

__version__ = "0.1.0"
