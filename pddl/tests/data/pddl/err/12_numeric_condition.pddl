; expect: 6:25 unsupported: numeric conditions
(define (domain trucks)
  (:predicates (moved ?t))
  (:functions (fuel ?t) - number)
  (:action drive :parameters (?t)
    :precondition (and (> (fuel ?t) 0))
    :effect (moved ?t)))
