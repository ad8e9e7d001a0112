# The hosts of a multi-host deployment (docs/multihost.md): one file, copied to every host and
# named by each host's manifest (deployment: ..., host: ROLE). Schema: libs/launch/include/lcdr/launch/hosts.h.
#
#   robot       lcdr-launch deploy/robot-sim.yaml   (or robot-hardware.yaml)
#   control     lcdr-launch deploy/control.yaml
#   supervisor  lcdr-launch deploy/supervisor.yaml  (DDS only)
#
# Edit the host names (what `hostname` prints on each computer), the LAN interfaces and the
# addresses. Every launcher checks at start that the URL's ttl reaches the other hosts and
# that multicast leaves on the interface named here.
description: the lab's three computers on one LAN

# ttl=1: the LAN, no router between the hosts. Each host needs a multicast route on its LAN
# interface: `ip route add 224.0.0.0/4 dev eth0` (docs/multihost.md).
lcm_url: "udpm://239.255.76.67:7667?ttl=1"

# The one cable-model setting: ${CABLE_MODEL} of every host's manifest, so the simulator on the
# robot host and the estimator on the control host agree (a --set CABLE_MODEL=... on one host
# only is refused at start).
cable_model: elastic

hosts:
  - role: robot              # the simulator or the drive gateway
    hostname: lcdr-robot
    interface: eth0
    address: 192.168.10.1
  - role: control            # estimator, controller, planner, DDS bridge
    hostname: lcdr-control
    interface: eth0
    address: 192.168.10.2
  - role: supervisor         # DDS only (lcdr-dds-supervisor): not on the LCM bus
    hostname: lcdr-supervisor
    interface: eth0
    address: 192.168.10.3
    lcm: false
