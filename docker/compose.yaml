# docker compose -f docker/compose.yaml up --build : builds the workspace and runs the demo.
services:
  demo:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    environment:
      ROS_DOMAIN_ID: "42"
      ROS_AUTOMATIC_DISCOVERY_RANGE: LOCALHOST
    volumes:
      - ../bags:/merging/bags
    command: ["make", "demo"]
