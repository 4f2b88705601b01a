"""panohead DDS client (Python) and scripted-client runner (issue #3).

``Client`` speaks the protocol of protocol/dds/panohead.idl with the QoS of qos.xml: it sends
requests and waits for the correlated reply ({client id, sequence number}), streams gaze targets,
and keeps the newest JointState and Status. ``python -m hil.client run SCRIPT.yaml`` runs a
script (see hil/client/script.py and hil/scripts/); ``python -m hil.client send enable`` is for
people at a terminal.
"""
from hil.client.client import REQUEST_KINDS, Client, RequestTimeout  # noqa: F401
