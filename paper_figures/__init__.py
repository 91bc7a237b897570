"""The scripts behind the paper's figures (run by ``simlie figures``; see README.md)."""
