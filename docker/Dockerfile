# The very same setup the Makefile runs, on a fresh Debian 12 with Python 3.11 and no ROS installed.
# BASE: a Debian 12 image; scripts/docker_check.sh builds one from Debian's packages where none can be pulled.
ARG BASE=debian:12
FROM ${BASE}
RUN apt-get update \
 && apt-get install -y --no-install-recommends python3.11 python3.11-venv python3.11-dev gcc g++ cmake make git ca-certificates \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /merging
COPY . .
RUN make setup
CMD ["make", "demo"]
