# BoxDepth proximity alerts: clearance per equipment class (metres, from the camera to the object's
# measured distance); an alert enters below the clearance and clears above clearance + alert_hysteresis.
# Classes not listed raise no alert. See doc/box_depth.md.
alerts:
  transformer: {clearance: 2.0}
  circuit_breaker: {clearance: 1.5}
  disconnector: {clearance: 1.5}
  oil_level_gauge: {clearance: 1.0}
alert_hysteresis: 0.2
