# The kart stack as an image: one `kart` program (every participant and the simulator are subcommands) and its
# profiles, on Debian bookworm. Built from the repository's top folder, with the scripts CI uses:
#   docker build -f docker/Dockerfile -t kart .
#   podman build --runtime runc --network=host -f docker/Dockerfile -t kart .
# Run the participants with the host's network and IPC namespaces (see docker/compose.yaml): the single-host
# profile moves clouds through shared memory, which only works when the containers share /dev/shm.

# --- build: the same scripts/build as CI, for the one program the image ships ---------------------------------
FROM debian:bookworm AS build
WORKDIR /src
# The build packages first, from the two files that name them: this layer stays cached while the source changes.
COPY scripts/build scripts/build
COPY scripts/lib/deps.sh scripts/lib/deps.sh
RUN scripts/build --deps-only && bash -c 'source scripts/lib/deps.sh && kart_install_packages ccache'
COPY . .
# ccache keeps its objects in a build cache, so that a change to a few files recompiles only those.
ENV CCACHE_DIR=/ccache
RUN --mount=type=cache,target=/ccache \
    scripts/build --build-dir /src/build --target kart \
      -DKART_BUILD_TESTS=OFF -DKART_BUILD_BENCHMARKS=OFF -DCMAKE_CXX_COMPILER_LAUNCHER=ccache \
 && ccache --show-stats | sed -n '/[Hh]its/p'

# --- runtime: the program, its shared libraries and its profiles ----------------------------------------------
FROM debian:bookworm AS runtime
COPY scripts/lib/deps.sh /tmp/deps.sh
RUN bash -c 'source /tmp/deps.sh && kart_install_runtime_packages' && rm -rf /tmp/deps.sh /var/lib/apt/lists/*
COPY --from=build /src/build/bin/kart /usr/local/bin/kart
# profiles_dir() also finds them here beside the program (bin/../share/kart/profiles); the variable says so plainly.
COPY profiles /usr/local/share/kart/profiles
ENV KART_PROFILES=/usr/local/share/kart/profiles
# A library missing from KART_RUNTIME_PACKAGES fails the build here rather than the first run.
RUN if ldd /usr/local/bin/kart | grep 'not found'; then \
      echo "add the packages of these libraries to KART_RUNTIME_PACKAGES in scripts/lib/deps.sh" >&2; exit 1; \
    fi \
 && kart --help >/dev/null
ENTRYPOINT ["kart"]
