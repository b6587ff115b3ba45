"""MAVLink: a companion runtime for a real vehicle (``companion``) and the simulator
presented as a MAVLink vehicle (``vehicle``); ``docs/tools/mavlink.md``.

``frames`` converts between MAVLink's NED/FRD and the project's REP 103 ENU/FLU; it,
``ez4`` (until a reader opens a port: pyserial) and ``pan`` need nothing but sonarnav;
the other modules need the ``mavlink`` extra (pymavlink).
"""
