; expect: 3:26 unsupported: durative actions (`:durative-actions`)
(define (domain rover)
  (:requirements :typing :durative-actions)
  (:predicates (ready ?r)))
