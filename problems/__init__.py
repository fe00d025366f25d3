"""Problem files shipped with mountopt (installed as the package data ``mountopt.problems``)."""
