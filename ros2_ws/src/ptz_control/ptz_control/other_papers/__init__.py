"""The related papers' policies: PSS (2008), mutual information (2010), the potential game."""
