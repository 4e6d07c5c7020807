"""Outputs: run folders, reports, results.json, CSV tables and PNG figures per scenario kind."""
