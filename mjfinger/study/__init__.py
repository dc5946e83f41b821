"""Studies over runs: the paper's findings and the reproduction scorecard, validation,
moment-arm and capability reports, sweeps (batch) and their sensitivity, benchmarks,
and the generated docs' provenance (docgen)."""
