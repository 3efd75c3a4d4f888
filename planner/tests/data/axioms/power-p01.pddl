; Optimal cost 2, by hand: the only free socket is a1 of strip1 (on, in the
; wall), where the heater is; unplugging the heater makes it cold and frees
; a1 for the lamp: (unplug heater a1) (plug lamp a1). One step is not
; enough: the lamp must be plugged and the heater must change.
(define (problem power-p01)
  (:domain power)
  (:objects wall strip1 lamp heater - node w1 a1 - socket)
  (:init (source wall) (strip strip1) (on strip1)
         (socket-of w1 wall) (socket-of a1 strip1)
         (in strip1 w1) (in heater a1) (loose lamp))
  (:goal (and (powered lamp) (cold heater))))
