; expect: 4:4 unsupported: durative actions
(define (domain rover)
  (:requirements :typing)
  (:durative-action drive
    :parameters (?r)
    :duration (= ?duration 5)
    :condition (at start (ready ?r))
    :effect (at end (moved ?r))))
