"""The radio's message sources: BSMs, simulated BSMs and superframes, each driven by a schedule."""
