"""zenomission: plan, simulate and fly pollutant-patch missions for small AUVs and USVs."""

__version__ = "0.1.0"
