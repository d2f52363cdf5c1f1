"""The course edition: the static book of the notebooks and the student edition without solutions."""
