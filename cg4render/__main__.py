from cg4render.cli import run

run()
