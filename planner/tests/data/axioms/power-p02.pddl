; Optimal cost 4, by hand. Lamp and radio must be plugged (2 steps) into a
; live strip, and both strips are off (1 more step: 3). If strip1 is
; switched on, the heater in a1 is powered and must be unplugged (4):
; (switch-on strip1) (unplug heater a1) (plug lamp a1) (plug radio a2).
; Keeping strip1 off needs strip2 live: the wall socket w1 holds strip1, so
; unplug strip1, plug strip2 in w1, switch it on and plug both (5).
(define (problem power-p02)
  (:domain power)
  (:objects wall strip1 strip2 lamp radio heater - node
            w1 a1 a2 b1 b2 - socket)
  (:init (source wall) (strip strip1) (strip strip2)
         (socket-of w1 wall) (socket-of a1 strip1) (socket-of a2 strip1)
         (socket-of b1 strip2) (socket-of b2 strip2)
         (in strip1 w1) (in heater a1) (free a2) (free b1) (free b2)
         (loose lamp) (loose radio) (loose strip2))
  (:goal (and (powered lamp) (powered radio) (cold heater))))
