# The two commands of this project (each sets up what it needs, once, in a cache outside the clone):
#   make demo   runs the demos (in a window, or rendered to files where there is no display);
#               `make demo SCENE=2d`, `3d`, `cave` or `terrain` picks one
#   make test   runs every test: lint, cargo test, Godot integration tests, meta-tests
.PHONY: demo test build bootstrap
demo:
	@tools/demo.sh $(SCENE)
test:
	@tools/test.sh
build: bootstrap
	@tools/build.sh
bootstrap:
	@tools/bootstrap.sh
# Not one of the two commands: benchmarks for the README (minutes, not run by CI).
.PHONY: bench
bench:
	@tools/bench.sh
# Not one of the two commands: the release zip build/sph_fluid-<version>.zip (Linux + Windows).
.PHONY: package
package:
	@tools/package.sh
