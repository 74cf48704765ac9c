"""The version of segfill-client (also in its ClientInfo: "segfill-client (python) X")."""

__version__ = "0.2.0"
