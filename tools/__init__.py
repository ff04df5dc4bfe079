"""Project tools run by developers (training the light-signal model, ...)."""
