# The very same setup the Makefile runs, on a fresh Debian 12 with Python 3.11 and no ROS installed.
FROM debian:12
RUN apt-get update \
 && apt-get install -y --no-install-recommends python3.11 python3.11-venv python3.11-dev gcc g++ cmake make git ca-certificates \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /merging
COPY . .
RUN make setup
CMD ["make", "demo"]
